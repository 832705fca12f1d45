// The embedded identifier: the project's own face detector and embedder (two small CNNs trained by
// tools/train_identity on faces the simulator renders, run through OpenCV DNN). The detector looks
// at the whole frame, shrunk to 128 x 96, and gives whether a face is there and its box; the
// embedder turns a square crop around that box (the size its manifest names) into a vector.
// Matching is by cosine similarity, with the threshold chosen on dev identities (the model folder's manifest.json).
#include <chrono>
#include <cmath>

#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include "dnn/dnn.h"
#include "identity/internal/backends.h"

namespace hitf::identity::internal {
namespace {

namespace fs = std::filesystem;

class EmbeddedIdentifier : public Identifier {
 public:
  EmbeddedIdentifier(const IdentitySetup& setup, const fs::path& dir, const nlohmann::json& manifest, MatchOptions match)
      : Identifier(match, setup) {
    const auto manifest_path = dir / "manifest.json";
    JsonReader m(manifest, manifest_path.string());
    const auto file = [&](const char* key) {
      const std::string name = m.String(key);
      if (!IsSafeFileName(name)) throw InputError(manifest_path.string(), key, std::string(kSafeFileNameRule));
      const fs::path path = dir / name;
      dnn::RequireModelFile(path, manifest_path.string() + ": " + key, "a model file (train one with tools/train_identity)");
      return path;
    };
    standardize_ = m.String("embedder_input") == "standardized";
    // the crop the embedder was trained on; models from before these fields cut 64 px at 1.15
    crop_size_px_ = int(m.Integer("crop_size", 64));
    if (crop_size_px_ < 8 || crop_size_px_ > 512) m.Fail("crop_size", "must be between 8 and 512 pixels");
    crop_scale_ = m.Number("crop_scale", 1.15);
    if (!(crop_scale_ >= 0.5 && crop_scale_ <= 3)) m.Fail("crop_scale", "must lie in [0.5, 3] (the crop's side over the face box's)");
    const fs::path detector_path = file("detector"), embedder_path = file("embedder");
    dnn::RequireDigest(detector_path, m.String("detector_sha256", ""), manifest_path.string() + ": detector_sha256");
    dnn::RequireDigest(embedder_path, m.String("embedder_sha256", ""), manifest_path.string() + ": embedder_sha256");
    detector_ = dnn::LoadOnnx(detector_path, "identity detector");
    embedder_ = dnn::LoadOnnx(embedder_path, "identity embedder");
    model_id_ = "embedded:" + dnn::FileFingerprint(embedder_path, "identity embedder");
    // one dry run each: a model OpenCV cannot run on the inputs this backend gives fails here
    try {
      const cv::Mat out = RunDetector(cv::Mat(kDetectorInputHeight, kDetectorInputWidth, CV_8UC3, cv::Scalar(0)));
      dnn::RequireFiniteOutputs({out}, detector_path);
      if (out.total() != 5) throw InputError(detector_path.string(), "", "gives " + std::to_string(out.total()) + " outputs; expected 5 (presence, cx, cy, w, h)");
    } catch (const cv::Exception& e) {
      throw InputError(detector_path.string(), "", "OpenCV DNN cannot run it on a 1x3x96x128 input: " + dnn::CvReason(e));
    }
    try {
      const std::vector<float> probe = RunEmbedder(cv::Mat(crop_size_px_, crop_size_px_, CV_8UC3, cv::Scalar(0)));
      dnn::RequireFiniteOutputs({cv::Mat(probe, true)}, embedder_path);
      dim_ = probe.size();
    } catch (const cv::Exception& e) {
      const std::string side = std::to_string(crop_size_px_);
      throw InputError(embedder_path.string(), "", "OpenCV DNN cannot run it on a 1x3x" + side + "x" + side +
                                                       " input (the manifest's crop_size): " + dnn::CvReason(e));
    }
  }

  std::string_view name() const override { return "embedded"; }
  std::string model_id() const override { return model_id_; }
  size_t embedding_size() const override { return dim_; }

  std::optional<FaceEmbedding> Embed(const FaceFrame& frame) override {
    if (frame.rgb.empty() || frame.rgb.type() != CV_8UC3) throw std::invalid_argument("identity: a face frame must be 8-bit RGB");
    cv::Mat small;
    cv::resize(frame.rgb, small, cv::Size(kDetectorInputWidth, kDetectorInputHeight), 0, 0, cv::INTER_AREA);
    const cv::Mat out = RunDetector(small);
    const float* o = out.ptr<float>();
    const double presence = 1.0 / (1.0 + std::exp(-double(o[0])));
    if (presence < 0.5) return std::nullopt;
    const double w = frame.rgb.cols, h = frame.rgb.rows;
    const double cx = o[1] * w, cy = o[2] * h, bw = std::max(2.0, o[3] * w), bh = std::max(2.0, o[4] * h);
    FaceEmbedding e;
    e.face.score = presence;
    e.face.box_px = {std::clamp(cx - bw / 2, 0.0, w), std::clamp(cy - bh / 2, 0.0, h), std::clamp(cx + bw / 2, 0.0, w),
                     std::clamp(cy + bh / 2, 0.0, h)};
    e.vector = RunEmbedder(FaceCrop(frame.rgb, {cx - bw / 2, cy - bh / 2, cx + bw / 2, cy + bh / 2}, crop_size_px_, crop_scale_));
    return e;
  }

 private:
  cv::Mat RunDetector(const cv::Mat& small_rgb) {
    detector_.setInput(cv::dnn::blobFromImage(small_rgb, 1.0 / 255.0));
    return detector_.forward().clone();
  }

  // the crop as RGB / 255; for a "standardized" model each channel at zero mean and unit spread
  // (the light's intensity and tint mostly cancel), as tools/train_identity trains it
  std::vector<float> RunEmbedder(const cv::Mat& crop_rgb) {
    cv::Mat crop;
    crop_rgb.convertTo(crop, CV_32FC3, 1.0 / 255.0);
    if (standardize_) {
      cv::Scalar mean, stddev;
      cv::meanStdDev(crop, mean, stddev);
      std::vector<cv::Mat> channels;
      cv::split(crop, channels);
      for (int c = 0; c < 3; ++c) channels[size_t(c)] = (channels[size_t(c)] - mean[c]) / std::max(stddev[c], 2.0 / 255.0);
      cv::merge(channels, crop);
    }
    embedder_.setInput(cv::dnn::blobFromImage(crop));
    const cv::Mat out = embedder_.forward();
    const float* p = out.ptr<float>();
    return std::vector<float>(p, p + out.total());
  }

  bool standardize_ = true;  // the manifest's embedder_input
  int crop_size_px_ = 64;    // the manifest's crop_size
  double crop_scale_ = 1.15;  // the manifest's crop_scale
  cv::dnn::Net detector_, embedder_;
  std::string model_id_;
  size_t dim_ = 0;
};

}  // namespace

std::unique_ptr<Identifier> MakeEmbeddedIdentifier(const IdentitySetup& setup) {
  const fs::path dir = setup.models_dir.empty() ? DataRoot() / "assets" / "models" / "identity" : setup.models_dir;
  const auto manifest_path = dir / "manifest.json";
  if (!fs::is_regular_file(manifest_path)) {
    throw InputError(manifest_path.string(), "", "no embedded identity model here (make one with hitf face-dataset and tools/train_identity)");
  }
  const nlohmann::json manifest = ReadJsonFile(manifest_path);
  JsonReader m(manifest, manifest_path.string());
  if (m.String("kind") != "hitf embedded identity") m.Fail("kind", "must be \"hitf embedded identity\"");
  if (m.String("metric", "cosine") != "cosine") m.Fail("metric", "the embedded identity matches by cosine");
  const std::string input = m.String("embedder_input");
  if (input != "standardized" && input != "raw") {
    m.Fail("embedder_input", "must be \"standardized\" (each channel of the crop at zero mean and unit spread) or \"raw\" (RGB / 255)");
  }
  // the threshold was chosen on dev identities; a setup's match overrides it
  MatchOptions match{Metric::kCosine, m.Number("threshold"), int(m.Integer("best_of", 1))};
  if (match.best_of < 1 || match.best_of > 1000) m.Fail("best_of", "must be between 1 and 1000");
  match.margin = m.Number("margin", 0.0);
  if (!(match.margin >= 0 && match.margin < 2)) m.Fail("margin", "a cosine margin must lie in [0, 2)");
  if (match.threshold <= -1 || match.threshold >= 1) m.Fail("threshold", "a cosine threshold must lie in (-1, 1)");
  return std::make_unique<EmbeddedIdentifier>(setup, dir, manifest, match);
}

}  // namespace hitf::identity::internal
