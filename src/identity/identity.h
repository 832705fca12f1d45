// hitf_identity: who sits at the desk, from the face camera's frames. A backend finds the face in a
// frame and embeds it; the embedding is matched against the enrolled templates (the gallery) by a
// distance threshold; a sliding-window vote over the frames confirms the active user (the paper's
// W = 10, T = 7 and a mean-confidence floor). Backends: embedded (a face detector and embedder
// trained by the project on its own renders, shipped in assets/models/identity), sface (YuNet and
// SFace, the paper's models, as the user's ONNX files through cv::FaceDetectorYN and
// cv::FaceRecognizerSF), oracle (the seated user, handed in through its constructor). No simulator
// here: backends take frames.
#pragma once

#include <array>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "common/common.h"

namespace hitf::identity {

/// One face-camera frame.
struct FaceFrame {
  cv::Mat rgb;            // CV_8UC3, RGB channel order, row 0 at the top
  double sim_time_s = 0;  // when it was taken (simulated seconds)
};

/// A face found in a frame: its image box (u0, v0, u1, v1, pixels) and the detector's score (0..1).
struct FaceDetection {
  std::array<double, 4> box_px{};
  double score = 0;
};

/// A face and its embedding (the vector templates store).
struct FaceEmbedding {
  FaceDetection face;
  std::vector<float> vector;
};

/// Enrolled templates: user id -> the embeddings stored for them.
using Gallery = std::map<std::string, std::vector<std::vector<float>>>;

/// How embeddings are compared. Cosine: the cosine similarity of the two vectors, a match when it is
/// at least `threshold`. Euclidean: the raw L2 distance, a match when it is below `threshold`
/// (the paper's tau = 10.734 is this, on SFace's unnormalized features, from DeepFace's defaults).
/// Euclidean-L2: the L2 distance of the unit-normalized vectors, a match below `threshold`.
enum class Metric { kCosine, kEuclidean, kEuclideanL2 };
/// "cosine" | "euclidean" | "euclidean_l2"; InputError naming `field` otherwise.
Metric ParseMetric(std::string_view name, const std::string& field = "--identity-metric");
std::string_view MetricName(Metric metric);

/// The matcher's settings. A backend has its own defaults (Identifier::match()).
struct MatchOptions {
  Metric metric = Metric::kCosine;
  double threshold = 0.5;
  int best_of = 1;  // a user's score: the mean of their `best_of` most similar templates (1: the nearest one)
  double margin = 0;  // a match also needs the nearest user this much closer than the second-nearest (0: the paper's rule)
};

/// What one frame says about who is there.
struct FrameIdentity {
  bool face_found = false;
  std::optional<std::string> user;  // the nearest enrolled user when within the threshold (and the margin); else unknown
  std::string nearest_user;         // the nearest enrolled user, matched or not ("" when the gallery is empty)
  double distance = 0;              // the metric's value to the nearest user (cosine: similarity)
  double confidence = 0;            // 0..1: how far past the threshold (0 at it or short of it, 1 a perfect match)
  FaceDetection face;
  std::vector<float> embedding;     // the face's embedding (empty without a face, and for the oracle)
  double elapsed_ms = 0;            // detection, embedding and matching, wall clock
};

/// The paper's sliding-window vote.
struct VoteOptions {
  int window = 10;                   // W: the last W frames vote
  int threshold = 7;                 // T: votes a user needs to be confirmed
  double min_mean_confidence = 0.1;  // ... and the mean confidence of those votes
};

/// The temporal vote over frame verdicts, backend-independent. The user named by the most of the
/// last W frames (the active user on a tie) is confirmed once they hold at least T of them with a
/// mean confidence of at least the floor. The active user ends (unknown: nobody confirmed) once T of
/// the last W frames do not name them (no face, no match, or someone else not yet confirmed);
/// otherwise it stays as it was. Deterministic; one thread at a time.
class TemporalVote {
 public:
  /// InputError when the window is below 1 or T is outside 1..W.
  explicit TemporalVote(VoteOptions options = {});
  /// Adds a frame's verdict and returns the active user after it.
  const std::optional<std::string>& Push(const FrameIdentity& frame);
  const std::optional<std::string>& active_user() const { return active_; }
  const VoteOptions& options() const { return options_; }
  /// Forgets every vote and the active user.
  void Reset();

 private:
  VoteOptions options_;
  std::deque<FrameIdentity> window_;
  std::optional<std::string> active_;
};

/// The confidence of a match: 0 at the threshold or short of it, rising to 1 for a perfect match.
double MatchConfidence(const MatchOptions& match, double distance);
/// The metric's value between two embeddings (cosine: similarity; the others: distances).
double CompareEmbeddings(Metric metric, const std::vector<float>& a, const std::vector<float>& b);
/// Whether a metric value is a match under `match`.
bool IsMatch(const MatchOptions& match, double distance);

/// The sface backend's user files.
struct SfaceModelFiles {
  std::filesystem::path detector;    // YuNet ONNX (face_detection_yunet_*.onnx), --yunet
  std::filesystem::path recognizer;  // SFace ONNX (face_recognition_sface_*.onnx), --sface
};

/// What an identifier is built with. Only the oracle reads `truth`.
struct IdentitySetup {
  std::filesystem::path models_dir;        // embedded: its model folder (empty: assets/models/identity)
  SfaceModelFiles sface;                   // sface: the user's ONNX files
  VoteOptions vote;
  std::optional<MatchOptions> match;       // empty: the backend's own metric and threshold
  std::optional<int> best_of;              // empty: the backend's own (MatchOptions::best_of)
  std::optional<double> margin;            // empty: the backend's own (MatchOptions::margin)
  std::function<std::optional<std::string>()> truth;  // oracle: who is seated (and enrolled), per frame
};

/// An identity backend with its gallery and vote. Move-free; one thread at a time.
class Identifier {
 public:
  virtual ~Identifier() = default;
  virtual std::string_view name() const = 0;
  /// What templates are made by: stored beside each template, and only templates of this model
  /// are matched (a gallery of another model would compare meaningless numbers).
  virtual std::string model_id() const = 0;
  /// The length of this model's embeddings (0 for the oracle, which makes none).
  virtual size_t embedding_size() const = 0;
  /// Finds the face in a frame and embeds it; std::nullopt when no face is found. The oracle,
  /// which needs no templates, returns std::nullopt.
  virtual std::optional<FaceEmbedding> Embed(const FaceFrame& frame) = 0;
  /// One frame's verdict, without the vote.
  virtual FrameIdentity Identify(const FaceFrame& frame);
  /// One frame in: its verdict enters the vote; returns the confirmed active user (std::nullopt:
  /// nobody confirmed, or an unknown person). The oracle answers its truth at once.
  virtual std::optional<std::string> Observe(const FaceFrame& frame);
  /// The active user after the last Observe.
  const std::optional<std::string>& active_user() const { return active_; }
  /// The last frame's verdict (after Observe).
  const FrameIdentity& last_frame() const { return last_; }
  /// Replaces the enrolled templates; InputError naming the user for an empty template or one whose
  /// length is not this model's embedding_size().
  void SetGallery(Gallery gallery);
  const Gallery& gallery() const { return gallery_; }
  const MatchOptions& match() const { return match_; }
  /// Forgets the vote (a new session).
  void ResetVote() {
    vote_.Reset();
    active_.reset();
  }

 protected:
  /// `backend_match` is the backend's own matcher; the setup's match and best_of override it.
  Identifier(MatchOptions backend_match, const IdentitySetup& setup);
  /// Matches an embedding against the gallery (the nearest user; within the threshold or unknown).
  FrameIdentity Match(const FaceEmbedding& embedding) const;
  MatchOptions match_;
  TemporalVote vote_;
  Gallery gallery_;
  FrameIdentity last_;
  std::optional<std::string> active_;
};

/// Backend names, default first.
std::vector<std::string> IdentifierBackendNames();
/// The default backend's name ("embedded").
std::string DefaultIdentityBackend();
/// Builds a backend by name; InputError naming the valid ones, or naming a bad model file.
std::unique_ptr<Identifier> MakeIdentifier(std::string_view name, const IdentitySetup& setup = {});
/// Whether the named backend is an oracle that reads who sits (IdentitySetup::truth) and looks at
/// no face frames; InputError for an unknown name.
bool IdentityNeedsGroundTruth(std::string_view name);

// ---------------------------------------------------------------------------------------------
// The embedded backend's image conventions (shared with the training-data writer)

/// The embedded detector's input: the frame resized to this size (width x height), RGB.
inline constexpr int kDetectorInputWidth = 128, kDetectorInputHeight = 96;
/// The crop `hitf face-dataset` writes for training an embedder: its side in pixels, and its side as
/// a multiple of the face box's larger side. A trained model's manifest records the crop it was
/// trained on (`crop_size`, `crop_scale`), and the embedded backend cuts that one.
inline constexpr int kFaceCropSize = 96;
inline constexpr double kFaceCropScale = 1.1;

/// The embedder's crop: a square around `box_px` (`scale` times its larger side, edge pixels
/// repeated past the image's border), resized to `size_px` x `size_px`. CV_8UC3 RGB.
cv::Mat FaceCrop(const cv::Mat& rgb, const std::array<double, 4>& box_px, int size_px = kFaceCropSize,
                 double scale = kFaceCropScale);

}  // namespace hitf::identity
