#include "harness/internal/recorder.h"

#include <cstdio>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace hitf::harness::internal {

void Recorder::StartVideo(std::function<std::optional<std::string>()> believed) {
  if (s_.options.video_dir.empty()) return;
  believed_ = std::move(believed);
  std::filesystem::create_directories(s_.options.video_dir);
  const auto path = SafeChildPath(s_.options.video_dir, s_.RunFileName(".mp4"), "episode '" + s_.script.name + "' video");
  video_.emplace(path, *s_.renderer, *s_.world, "overview", 2 * s_.options.face_rate_hz);
  s_.executor->SetObserver([this](const sim::World&) { VideoFrame(); }, 1.0 / s_.options.face_rate_hz);
}

void Recorder::FinishVideo() {
  if (video_) VideoFrame();
  video_.reset();
}

void Recorder::VideoFrame() {
  if (!video_) return;
  char clock[32];
  std::snprintf(clock, sizeof clock, "t = %.1f s", s_.world->time_s());
  const std::string who = "seated: " + s_.seated.value_or("nobody") + "   believed: " + believed_().value_or("nobody");
  video_->Frame(*s_.world, {s_.ConfigLabel() + "   " + s_.script.name + " (seed " + std::to_string(s_.options.seed) + ")   " + clock, who,
                            step_, decision_.empty() ? "no decision yet" : decision_, rating_});
}

void Recorder::ShowDecision(const std::string& object, const DecisionRow& row, const UserProfile& rater, bool executed) {
  if (!video_) return;
  decision_ = "decided: " + object + " -> " + (row.decided_region.empty() ? "nothing" : "region " + row.decided_region) + " (" +
              (executed ? std::string(DecisionOutcomeName(row.status)) : std::string("placing")) + ")";
  rating_ = "rated " + std::to_string(row.likert) + "/5: " + rater.user_id + " wants it in " + row.preferred_region;
}

void Recorder::Picture(int index, const char* when) {
  if (s_.options.pictures_dir.empty()) return;
  std::filesystem::create_directories(s_.options.pictures_dir);
  const sim::Frame f = s_.renderer->Render(*s_.world, "overview", {true, false, false});
  if (f.rgb.empty()) return;
  cv::Mat bgr;
  cv::cvtColor(f.rgb, bgr, cv::COLOR_RGB2BGR);
  const auto path = SafeChildPath(s_.options.pictures_dir,
                                  s_.script.name + "_seed" + std::to_string(s_.options.seed) + "_step" + std::to_string(index) + "_" + when + ".png",
                                  "episode '" + s_.script.name + "' picture");
  if (!cv::imwrite(path.string(), bgr)) throw std::runtime_error("cannot write " + path.string());
}

}  // namespace hitf::harness::internal
