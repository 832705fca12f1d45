// The kinematic executor: checks the target honestly (on the desk, inside the workspace, free),
// then puts the object there and lets physics settle.
#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "planning/internal/placement.h"

namespace hitf::planning {
namespace {

class KinematicExecutor : public Executor {
 public:
  explicit KinematicExecutor(ExecutorConfig config) : config_(config) {}
  std::string_view name() const override { return "kinematic"; }

  // the refusals Place gives, judged among the obstacles as seen
  std::optional<Infeasibility> Check(const sim::World& world, const PlaceRequest& request) override {
    geometry::Footprint at;
    at.center_xy_m = request.target_xy_m;
    at.yaw_rad = request.yaw_rad;
    at.half_extents_m = request.half_extents_m ? *request.half_extents_m
                                               : (request.seen ? request.seen->footprint.half_extents_m : Eigen::Vector2d(0.05, 0.05));
    std::vector<std::pair<std::string, geometry::Footprint>> others;
    for (const auto& o : request.obstacles) {
      if (o.name != request.object) others.emplace_back(o.name, o.footprint);
    }
    if (auto refusal = internal::RefuseTarget(world.manifest().desk, at, others, config_)) return Infeasibility{refusal->first, refusal->second};
    return std::nullopt;
  }

  ExecutionOutcome Place(sim::World& world, const PlaceRequest& request) override {
    ExecutionOutcome out;
    const double start = world.time_s();
    const sim::ObjectInfo* info = world.library().Find(request.object);
    const auto names = world.ObjectNames();
    if (!info || std::find(names.begin(), names.end(), request.object) == names.end()) {
      out.status = ExecutionStatus::kUnknownObject;
      out.detail = "no object '" + request.object + "' in the scene";
      return out;
    }
    out.final_state = world.ObjectStateOf(request.object);
    // the object's yaw that lays its long side along the requested footprint's long side
    double yaw = request.yaw_rad;
    if (request.half_extents_m) {
      const bool long_x = info->size_m[0] >= info->size_m[1];
      const bool want_long_x = request.half_extents_m->x() >= request.half_extents_m->y();
      if (long_x != want_long_x) yaw += M_PI / 2;
    }
    // the object's origin for its footprint centre at the target
    const Eigen::Vector2d origin =
        request.target_xy_m - Eigen::Rotation2Dd(yaw) * Eigen::Vector2d(info->bbox_center_m[0], info->bbox_center_m[1]);
    const sim::Footprint footprint = info->FootprintAt(origin, yaw);
    if (auto refusal = internal::RefuseTarget(world.manifest().desk, footprint, world.FootprintsOnDesk(request.object), config_)) {
      out.status = refusal->first;
      out.detail = refusal->second;
      return out;
    }
    world.SetObjectPose(request.object, origin, yaw);
    StepObserved(world, std::max(1, int(std::lround(config_.settle_s / world.timestep_s()))));
    out.sim_time_s = world.time_s() - start;
    internal::JudgeRest(world, request.object, footprint.center_xy_m, footprint.yaw_rad, config_, &out);
    return out;
  }

 private:
  ExecutorConfig config_;
};

}  // namespace

std::unique_ptr<Executor> MakeKinematicExecutor(const ExecutorConfig& config) {
  return std::make_unique<KinematicExecutor>(config);
}

}  // namespace hitf::planning
