// What the system under test senses in an episode run: desk looks through perception (with the
// camera's errors, and a cache of the last look at a resting desk) and face frames through the
// identifier, in simulated time. Also the harness's own ground truth of which object each
// perceived label is, for rating (never shown to the system).
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <random>
#include <string>

#include <opencv2/core.hpp>

#include "harness/internal/episode_state.h"
#include "identity/identity.h"
#include "perception/perception.h"
#include "sim/sim.h"

namespace hitf::harness::internal {

/// Which object on the desk a detection at `xy` (world, on the desk top) is: the one whose true
/// footprint holds it (the nearest centre when several do); none for a phantom. The harness's
/// bookkeeping for rating and studies, never shown to the system under test.
std::optional<std::string> ObjectAt(const sim::World& world, const Eigen::Vector2d& xy);

/// The desk camera and the face camera of one run. Not thread-safe; one per run.
class Sensing {
 public:
  /// Builds the perception backend and the depth-noise model for `state`'s world (which must exist).
  explicit Sensing(EpisodeState& state);

  /// The identifier of this run, then enrollment of everyone the script seats (as far as they
  /// consent): the configured backend where β is (S3), the oracle elsewhere (S1 and S2 keep no
  /// per-user history, so who sits changes nothing they decide).
  void StartIdentity();
  /// Who the identifier believes sits (its vote), after an oracle's immediate answer.
  std::optional<std::string> Believed();
  /// Who the identifier believes sits, without observing (for overlays); none before StartIdentity.
  std::optional<std::string> BelievedNow() const;

  /// Advances simulated time by `seconds`, looking at the desk every observe period.
  void Wait(double seconds);
  /// A look at the desk, fed to the pipeline (its scene events logged) with the believed user;
  /// updates truth_of_label().
  perception::Observation Look();
  /// Called on every face-camera beat (for the video), after the face frame.
  void OnFaceBeat(std::function<void()> callback) { on_face_beat_ = std::move(callback); }

  /// Perceived label -> the object it is, in the latest look (labels on no object are absent).
  const std::map<std::string, std::string>& truth_of_label() const { return truth_of_label_; }
  /// ... in any look of this run (β keeps labels from earlier looks).
  const std::map<std::string, std::string>& ever_truth_of_label() const { return ever_truth_of_label_; }
  /// Whether the person seated is a stranger or a refuser: not enrolled with biometric consent.
  bool StrangerSeated() const { return s_.seated && !genuine_.count(*s_.seated); }

 private:
  perception::PerceptionSetup PerceptionSetupOf();
  perception::RgbdFrame DeskFrame();
  perception::Observation LookAtDesk();
  void LogEvents(const std::vector<pipeline::SceneEvent>& events);
  void WatchFace();
  void CountWindow();
  void StepWatchingFaces(int steps);
  void Enroll(const std::string& id, identity::Gallery& gallery);

  EpisodeState& s_;
  std::unique_ptr<perception::Perception> perception_;
  std::optional<sim::DepthNoise> depth_noise_;
  std::optional<perception::Observation> last_look_;  // the last fresh observation, whether the world rested then,
  bool looked_at_rest_ = false;                       // and the world's revision at the time
  uint64_t look_revision_ = 0;
  sim::Frame last_frame_;      // the latest desk frame (with the camera's errors) and ...
  cv::Mat last_clean_depth_;   // ... its depth without them (the oracle's ground truth)
  std::map<std::string, std::string> truth_of_label_, ever_truth_of_label_;
  std::unique_ptr<identity::Identifier> identity_;
  std::set<std::string> genuine_;             // enrolled with biometric consent: whom a perfect recognizer knows
  std::optional<std::string> watched_seat_;   // who sat at the last face frame, and for how many frames
  int frames_on_seat_ = 0;
  bool identity_sees_faces_ = false;  // false: the oracle (no face frames rendered)
  std::mt19937_64 face_rng_;          // the face conditions of each face frame
  int face_countdown_ = 0;            // physics steps to the next face frame
  std::function<void()> on_face_beat_;
};

}  // namespace hitf::harness::internal
