// The kinematic executor: checks the target honestly (on the desk, inside the workspace, free),
// then puts the object there and lets physics settle.
#include <cmath>

#include <Eigen/Geometry>

#include "planning/planning.h"

namespace hitf::planning {
namespace {

class KinematicExecutor : public Executor {
 public:
  explicit KinematicExecutor(ExecutorConfig config) : config_(config) {}
  std::string_view name() const override { return "kinematic"; }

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
    const sim::Desk& desk = world.manifest().desk;
    const Eigen::Vector2d t = request.target_xy_m;
    // the object's yaw that lays its long side along the requested footprint's long side
    double yaw = request.yaw_rad;
    if (request.half_extents_m) {
      const bool long_x = info->size_m[0] >= info->size_m[1];
      const bool want_long_x = request.half_extents_m->x() >= request.half_extents_m->y();
      if (long_x != want_long_x) yaw += M_PI / 2;
    }
    // the object's origin for its footprint centre at the target
    const Eigen::Vector2d origin = t - Eigen::Rotation2Dd(yaw) * Eigen::Vector2d(info->bbox_center_m[0], info->bbox_center_m[1]);
    const sim::Footprint footprint = info->FootprintAt(origin, yaw);
    if (!desk.Contains(t.x(), t.y())) {
      out.status = ExecutionStatus::kOffDesk;
      out.detail = "target is off the desk";
      return out;
    }
    if (!desk.Contains(footprint, config_.workspace_margin_m)) {
      out.status = ExecutionStatus::kOutsideWorkspace;
      out.detail = "the object would reach within " + std::to_string(int(std::lround(1000 * config_.workspace_margin_m))) +
                   " mm of the desk edge";
      return out;
    }
    for (const auto& [other, theirs] : world.FootprintsOnDesk(request.object)) {
      if (footprint.Overlaps(theirs, config_.clearance_m)) {
        out.status = ExecutionStatus::kTargetOccupied;
        out.detail = "target is taken by " + other;
        return out;
      }
    }
    world.SetObjectPose(request.object, origin, yaw);
    world.Step(std::max(1, int(std::lround(config_.settle_s / world.timestep_s()))));
    out.final_state = world.ObjectStateOf(request.object);
    out.sim_time_s = world.time_s() - start;
    if (!out.final_state.on_desk || !out.final_state.upright) {
      out.status = ExecutionStatus::kFellOver;
      out.detail = out.final_state.on_desk ? "not upright after settling" : "left the desk";
    } else if ((out.final_state.position_world_m.head<2>() - origin).norm() > config_.max_target_error_m) {
      out.status = ExecutionStatus::kMissedTarget;
      out.detail = "came to rest away from the target";
    }
    return out;
  }

 private:
  ExecutorConfig config_;
};

}  // namespace

std::string_view ExecutionStatusName(ExecutionStatus status) {
  switch (status) {
    case ExecutionStatus::kPlaced: return "placed";
    case ExecutionStatus::kTargetOccupied: return "target_occupied";
    case ExecutionStatus::kOffDesk: return "off_desk";
    case ExecutionStatus::kOutsideWorkspace: return "outside_workspace";
    case ExecutionStatus::kFellOver: return "fell_over";
    case ExecutionStatus::kMissedTarget: return "missed_target";
    case ExecutionStatus::kUnknownObject: return "unknown_object";
  }
  return "unknown";
}

std::vector<std::string> ExecutorBackendNames() { return {"kinematic"}; }

std::unique_ptr<Executor> MakeExecutor(std::string_view name, const ExecutorConfig& config) {
  if (name == "kinematic") return std::make_unique<KinematicExecutor>(config);
  throw InputError("--executor", "", "unknown executor backend '" + std::string(name) + "' (valid: " + JoinNames(ExecutorBackendNames()) + ")");
}

}  // namespace hitf::planning
