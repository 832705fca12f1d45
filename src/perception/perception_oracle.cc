// The oracle perception: ground truth, but only what the desk camera sees. Labels come from the
// true segmentation of the frame, positions from deprojecting each object's true depth pixels, the
// class word and the colour, shape and material from the object library. Occluded objects (too few
// pixels) are not detected.
#include <algorithm>
#include <chrono>

#include "common/common.h"
#include "perception/internal/backends.h"
#include "perception/internal/desk_vision.h"

namespace hitf::perception::internal {
namespace {

constexpr int kMinPixels = 25;  // fewer visible pixels: not detected

class OraclePerception : public Perception {
 public:
  OraclePerception(geometry::Desk desk, OracleTruth truth) : desk_(std::move(desk)), truth_(std::move(truth)) {}
  std::string_view name() const override { return "oracle"; }

  Observation Observe(const RgbdFrame& frame) override {
    const auto start = std::chrono::steady_clock::now();
    Observation obs;
    obs.sim_time_s = frame.sim_time_s;
    const TruthFrame truth = truth_.truth_of(frame);
    if (truth.labels.empty() || truth.labels.type() != CV_32SC1 || truth.depth_m.type() != CV_32FC1 || truth.labels.size() != truth.depth_m.size()) {
      throw std::runtime_error("oracle perception needs segmentation and depth frames (a GL renderer); got none");
    }
    // which label indices are objects (the rest is desk, arm, user, room)
    std::vector<const ObjectTruth*> object_of(truth_.label_names.size(), nullptr);
    for (size_t i = 0; i < truth_.label_names.size(); ++i) {
      const auto it = truth_.objects.find(truth_.label_names[i]);
      if (it != truth_.objects.end()) object_of[i] = &it->second;
    }
    std::map<int, cv::Rect> boxes;
    for (int v = 0; v < truth.labels.rows; ++v) {
      const int* row = truth.labels.ptr<int>(v);
      for (int u = 0; u < truth.labels.cols; ++u) {
        const int label = row[u];
        if (label <= 0 || size_t(label) >= object_of.size() || !object_of[size_t(label)]) continue;
        auto [it, inserted] = boxes.emplace(label, cv::Rect(u, v, 1, 1));
        if (!inserted) it->second |= cv::Rect(u, v, 1, 1);
      }
    }
    RgbdFrame clean = frame;
    clean.depth_m = truth.depth_m;
    for (const auto& [label, box] : boxes) {
      const cv::Mat mask = truth.labels(box) == label;
      if (cv::countNonZero(mask) < kMinPixels) continue;
      const ObjectTruth& object = *object_of[size_t(label)];
      Detection d;
      if (!AnchorOnDesk(clean, desk_, box, mask, &d)) continue;
      d.label = object.name;
      d.class_name = object.class_name;
      // what the paper's attribute head gives; category and function are not perceived
      d.tags = {{"color", object.color}, {"shape", object.shape}, {"material", object.material}};
      d.tag_confidence = {{"color", 1.0}, {"shape", 1.0}, {"material", 1.0}};
      obs.detections.push_back(std::move(d));
    }
    std::sort(obs.detections.begin(), obs.detections.end(), [](const Detection& a, const Detection& b) { return a.label < b.label; });
    obs.elapsed_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return obs;
  }

 private:
  geometry::Desk desk_;
  OracleTruth truth_;
};

}  // namespace

std::unique_ptr<Perception> MakeOraclePerception(const PerceptionSetup& setup) {
  if (!setup.truth || !setup.truth->truth_of) {
    throw InputError("--perception", "", "the oracle perception needs the simulator's ground truth (it runs only inside the harness)");
  }
  return std::make_unique<OraclePerception>(setup.desk, *setup.truth);
}

}  // namespace hitf::perception::internal
