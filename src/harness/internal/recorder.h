// What an episode run records for people to look at: the overview camera as an MP4 with an
// overlay (RunOptions::video_dir) and PNGs before and after each tidy (RunOptions::pictures_dir).
// Recording never changes what the run does.
#pragma once

#include <functional>
#include <optional>
#include <string>

#include "harness/internal/episode_state.h"
#include "sim/sim.h"

namespace hitf::harness::internal {

/// The run's video and pictures. Not thread-safe; one per run.
class Recorder {
 public:
  explicit Recorder(EpisodeState& state) : s_(state) {}

  /// Opens the video when the options ask for one, and has the executor call VideoFrame during the
  /// arm's motions, one frame per face-camera period (0.2 s) of simulated time, played at twice
  /// real time. Needs the renderer and the executor. `believed` tells the overlay who the system
  /// believes sits.
  void StartVideo(std::function<std::optional<std::string>()> believed);
  /// Closes the video (the file is complete), after a last frame.
  void FinishVideo();
  /// One video frame with the overlay (if recording): config, episode and time; who sits and who
  /// the system believes sits; the step; the latest decision and its rating.
  void VideoFrame();
  /// The overlay's step line ("step 3/12: tidy").
  void SetStep(std::string line) { step_ = std::move(line); }
  /// The overlay's decision lines: the object, the region decided, what the arm did (once
  /// `executed`; "placing" before) and the user's rating of the decision.
  void ShowDecision(const std::string& object, const DecisionRow& row, const UserProfile& rater, bool executed);
  /// The overview camera as a PNG for step `index` ("before" or "after" a tidy), when asked for.
  void Picture(int index, const char* when);

 private:
  EpisodeState& s_;
  std::optional<sim::VideoRecorder> video_;
  std::string step_, decision_, rating_;
  std::function<std::optional<std::string>()> believed_;
};

}  // namespace hitf::harness::internal
