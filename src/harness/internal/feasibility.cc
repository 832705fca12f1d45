#include "harness/internal/feasibility.h"

#include <cmath>

namespace hitf::harness::internal {

planning::PlaceRequest PlaceRequestFor(const std::string& label, const std::string& object, const geometry::Footprint& at,
                                       const std::vector<perception::Detection>& detections) {
  planning::PlaceRequest request{object, at.center_xy_m, at.yaw_rad, at.half_extents_m, std::nullopt, {}};
  for (const auto& det : detections) {
    planning::SeenObject seen{det.label, det.footprint, det.height_m};
    if (det.label == label) {
      seen.name = object;
      request.seen = seen;
    } else {
      request.obstacles.push_back(std::move(seen));
    }
  }
  return request;
}

std::optional<std::string> ExecutorFeasibility::WhyNot(const std::string& object, const geometry::Footprint& at,
                                                       const std::vector<perception::Detection>& scene, double revision) {
  const bool cacheable = revision >= 0;
  const Key key{object, std::lround(at.center_xy_m.x() * 1000), std::lround(at.center_xy_m.y() * 1000),
                std::lround(at.yaw_rad * 1800 / M_PI)};
  if (cacheable) {
    if (revision != revision_) {
      cache_.clear();
      untakeable_.clear();
      revision_ = revision;
    }
    if (const auto it = cache_.find(key); it != cache_.end()) {
      return it->second;
    }
    if (untakeable_.count(object)) {
      return std::nullopt;
    }
  }
  std::optional<std::string> why;
  // an object the arm cannot take where it stands rules out no target: the executor says so itself
  if (const auto no = executor_.Check(world_, PlaceRequestFor(object, object, at, scene))) {
    if (!no->at_grasp) why = std::string(planning::ExecutionStatusName(no->status)) + ": " + no->detail;
    else if (cacheable) untakeable_.insert(object);
  }
  if (cacheable) cache_[key] = why;
  return why;
}

}  // namespace hitf::harness::internal
