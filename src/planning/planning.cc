// What every executor shares: outcome names, the refusals, judging where an object came to rest,
// the ground-truth view for isolating the arm, the observer, and the backend table.
#include <chrono>
#include <cmath>

#include <nlohmann/json.hpp>

#include "planning/internal/motion.h"
#include "common/factory_table.h"
#include "common/enum_table.h"
#include "planning/internal/placement.h"

namespace hitf::planning {

constexpr auto kExecutionStatusNames = MakeEnumTable<ExecutionStatus>({{ExecutionStatus::kPlaced, "placed"},
                                                                        {ExecutionStatus::kTargetOccupied, "target_occupied"},
                                                                        {ExecutionStatus::kOffDesk, "off_desk"},
                                                                        {ExecutionStatus::kOutsideWorkspace, "outside_workspace"},
                                                                        {ExecutionStatus::kFellOver, "fell_over"},
                                                                        {ExecutionStatus::kMissedTarget, "missed_target"},
                                                                        {ExecutionStatus::kUnknownObject, "unknown_object"},
                                                                        {ExecutionStatus::kNotSeen, "not_seen"},
                                                                        {ExecutionStatus::kNoIk, "no_ik"},
                                                                        {ExecutionStatus::kNoPlan, "no_plan"},
                                                                        {ExecutionStatus::kGraspFailed, "grasp_failed"},
                                                                        {ExecutionStatus::kDropped, "dropped"},
                                                                        {ExecutionStatus::kCollision, "collision"}});

std::string_view ExecutionStatusName(ExecutionStatus status) { return kExecutionStatusNames.Name(status); }

std::vector<ExecutionStatus> AllExecutionStatuses() { return kExecutionStatusNames.Values(); }

bool ObjectMayHaveMoved(ExecutionStatus status) {
  switch (status) {
    case ExecutionStatus::kPlaced:
    case ExecutionStatus::kMissedTarget:
    case ExecutionStatus::kFellOver:
    case ExecutionStatus::kDropped:
    case ExecutionStatus::kCollision:
    case ExecutionStatus::kGraspFailed: return true;
    default: return false;
  }
}

nlohmann::json ExecutionOutcome::ToJson() const {
  return {{"status", ExecutionStatusName(status)},
          {"detail", detail},
          {"grasp", grasp},
          {"attempts", attempts},
          {"plans", plans},
          {"plan_time_ms", 1000 * plan_time_s},
          {"sim_time_s", sim_time_s},
          {"wall_s", wall_s},
          {"real_time_factor", wall_s > 0 ? sim_time_s / wall_s : 0.0},
          {"position_error_mm", 1000 * position_error_m},
          {"yaw_error_deg", yaw_error_deg},
          {"max_contact_force_n", max_contact_force_n},
          {"contact_object", contact_object},
          {"final_pose", {{"x_m", final_state.position_world_m.x()},
                          {"y_m", final_state.position_world_m.y()},
                          {"z_m", final_state.position_world_m.z()},
                          {"yaw_deg", final_state.yaw_rad * 180 / M_PI},
                          {"upright", final_state.upright},
                          {"on_desk", final_state.on_desk}}}};
}

SeenObject SeenFromTruth(const sim::World& world, std::string_view object) {
  const sim::ObjectState s = world.ObjectStateOf(object);
  const sim::ObjectInfo& info = world.library().Get(object);
  SeenObject seen;
  seen.name = s.name;
  seen.footprint = info.FootprintAt(s.position_world_m.head<2>(), s.yaw_rad);
  seen.height_m = s.position_world_m.z() + info.bbox_center_m[2] + info.size_m[2] / 2 - world.manifest().desk.top_z_m;
  return seen;
}

std::vector<SeenObject> SeenOthersFromTruth(const sim::World& world, std::string_view except) {
  std::vector<SeenObject> out;
  for (const auto& s : world.ObjectStates()) {
    if (s.name != except && s.on_desk) out.push_back(SeenFromTruth(world, s.name));
  }
  return out;
}

void Executor::SetObserver(std::function<void(const sim::World&)> observer, double period_s) {
  observer_ = std::move(observer);
  observer_period_s_ = period_s;
  next_observation_s_ = -1;
}

void Executor::StepObserved(sim::World& world, int steps) {
  if (!observer_) {
    world.Step(steps);
    return;
  }
  for (int i = 0; i < steps; ++i) {
    if (world.time_s() >= next_observation_s_) {
      observer_(world);
      next_observation_s_ = world.time_s() + observer_period_s_;
    }
    world.Step(1);
  }
}

namespace internal {

std::optional<std::pair<ExecutionStatus, std::string>> RefuseTarget(const geometry::Desk& desk,
                                                                    const geometry::Footprint& at_target,
                                                                    const std::vector<std::pair<std::string, geometry::Footprint>>& others,
                                                                    const ExecutorConfig& config) {
  const Eigen::Vector2d t = at_target.center_xy_m;
  if (!desk.Contains(t.x(), t.y())) return std::make_pair(ExecutionStatus::kOffDesk, std::string("target is off the desk"));
  if (!desk.Contains(at_target, config.workspace_margin_m)) {
    return std::make_pair(ExecutionStatus::kOutsideWorkspace,
                          "the object would reach within " + std::to_string(int(std::lround(1000 * config.workspace_margin_m))) +
                              " mm of the desk edge");
  }
  for (const auto& [other, theirs] : others) {
    if (at_target.Overlaps(theirs, config.clearance_m)) {
      return std::make_pair(ExecutionStatus::kTargetOccupied, "target is taken by " + other);
    }
  }
  return std::nullopt;
}

double HalfTurnDifference(double to_rad, double from_rad) {
  double d = std::fmod(to_rad - from_rad, M_PI);
  if (d < -M_PI / 2) d += M_PI;
  if (d >= M_PI / 2) d -= M_PI;
  return d;
}

void JudgeRest(const sim::World& world, const std::string& object, const Eigen::Vector2d& target_xy_m, double target_yaw_rad,
               const ExecutorConfig& config, ExecutionOutcome* out) {
  out->final_state = world.ObjectStateOf(object);
  const sim::ObjectInfo& info = world.library().Get(object);
  const geometry::Footprint rest = info.FootprintAt(out->final_state.position_world_m.head<2>(), out->final_state.yaw_rad);
  out->position_error_m = (rest.center_xy_m - target_xy_m).norm();
  out->yaw_error_deg = std::abs(HalfTurnDifference(rest.yaw_rad, target_yaw_rad)) * 180 / M_PI;
  if (out->status != ExecutionStatus::kPlaced) return;
  if (!out->final_state.on_desk || !out->final_state.upright) {
    out->status = ExecutionStatus::kFellOver;
    out->detail = out->final_state.on_desk ? "not upright after settling" : "left the desk";
  } else if (out->position_error_m > config.max_target_error_m) {
    out->status = ExecutionStatus::kMissedTarget;
    out->detail = "came to rest " + std::to_string(int(std::lround(1000 * out->position_error_m))) + " mm from the target";
  }
}

std::vector<sim::ArmJoints> StraightPath(const sim::ArmKinematics& kin, const sim::ArmJoints& a, const sim::ArmJoints& b, const IkOptions& ik) {
  const Eigen::Isometry3d ta = kin.ToolPose(a), tb = kin.ToolPose(b);
  const double length = (tb.translation() - ta.translation()).norm();
  const int n = std::max(1, int(std::ceil(length / 0.01)));
  std::vector<sim::ArmJoints> path = {a};
  IkOptions step = ik;
  step.restarts = 0;
  const Eigen::Quaterniond qa(ta.linear()), qb(tb.linear());
  for (int i = 1; i < n; ++i) {
    const double s = double(i) / n;
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = qa.slerp(s, qb).toRotationMatrix();
    t.translation() = ta.translation() + s * (tb.translation() - ta.translation());
    const IkResult r = SolveIk(kin, t, path.back(), path.back(), step);
    if (!r.ok()) break;  // the end pose is known good: go straight to it
    path.push_back(r.q);
  }
  path.push_back(b);
  return path;
}

bool PathClear(const CollisionChecker& checker, const std::vector<sim::ArmJoints>& path, double check_step_rad, std::string* blocked) {
  for (size_t i = 1; i < path.size(); ++i) {
    if (!checker.SegmentValid(path[i - 1], path[i], check_step_rad)) {
      *blocked = checker.FirstCollision(path[i]).value_or("between waypoints");
      return false;
    }
  }
  return true;
}

}  // namespace internal

sim::ArmJoints ReadyPosture(const sim::World& world, const Eigen::Vector2d& xy_m) {
  const Eigen::Vector3d base = world.arm().base_world.translation();
  sim::ArmJoints q;
  q << std::atan2(-(xy_m.x() - base.x()), xy_m.y() - base.y()), -0.5, -1.6, -1.04, 0, 0;
  return q;
}

std::unique_ptr<Executor> MakeKinematicExecutor(const ExecutorConfig& config);
std::unique_ptr<Executor> MakeArmExecutor(const ExecutorConfig& config);

namespace {

struct Backend {
  const char* name;
  std::unique_ptr<Executor> (*make)(const ExecutorConfig&);
  bool needs_calibration;  // acts through the desk camera's calibrated pose
};
constexpr Backend kBackends[] = {
    {"arm", MakeArmExecutor, true},
    {"kinematic", MakeKinematicExecutor, false},
};

const Backend& BackendNamed(std::string_view name) { return FindBackend(kBackends, name, "--executor", "executor"); }

}  // namespace

std::vector<std::string> ExecutorBackendNames() { return BackendNamesOf(kBackends); }
std::string DefaultExecutorBackend() { return ExecutorBackendNames().front(); }

std::unique_ptr<Executor> MakeExecutor(std::string_view name, const ExecutorConfig& config) {
  if (config.grasp != "auto" && config.grasp != "pinch" && config.grasp != "suction") {
    throw InputError("grasp", "", "unknown grasp '" + config.grasp + "' (valid: auto, pinch, suction)");
  }
  return BackendNamed(name).make(config);
}

bool ExecutorNeedsCalibration(std::string_view name) { return BackendNamed(name).needs_calibration; }

}  // namespace hitf::planning

namespace hitf::planning::internal {

bool FollowPath(sim::World& world, const std::vector<sim::ArmJoints>& path, const MotionLimits& limits,
                const std::function<void()>& step, Trajectory::Timing timing, const std::function<bool()>& stop) {
  const Trajectory trajectory = Trajectory::FromPath(path, limits, timing);
  const double dt = world.timestep_s();
  sim::ArmJoints q, qd;
  for (double t = 0; t < trajectory.duration_s(); t += dt) {
    trajectory.Sample(t + dt, &q, &qd);
    world.SetArmTargets(q, qd);
    step();
    if (stop && stop()) {
      world.SetArmTargets(world.ArmJointPositions());
      return false;
    }
  }
  world.SetArmTargets(path.back());
  for (int i = 0; i < int(1.0 / dt); ++i) {
    if ((world.ArmJointPositions() - path.back()).cwiseAbs().maxCoeff() < 2e-3 &&
        world.ArmJointVelocities().cwiseAbs().maxCoeff() < 0.02) {
      break;
    }
    step();
  }
  return true;
}


}  // namespace hitf::planning::internal
