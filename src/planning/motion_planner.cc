// Joint-space motion planning with OMPL (the planner named in the config, RRTConnect by default),
// greedy shortcutting, and the time parameterization of the result.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/est/EST.h>
#include <ompl/geometric/planners/kpiece/BKPIECE1.h>
#include <ompl/geometric/planners/kpiece/KPIECE1.h>
#include <ompl/geometric/planners/kpiece/LBKPIECE1.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/rrt/BiTRRT.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/geometric/planners/sbl/SBL.h>
#include <ompl/util/Console.h>

#include "planning/planning.h"
#include "common/enum_table.h"

namespace hitf::planning {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

// a uniform sampler with its own seed, so that a plan depends on its seed and nothing else
class SeededSampler : public ob::RealVectorStateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, uint32_t seed) : ob::RealVectorStateSampler(space) { rng_.setLocalSeed(seed); }
};

ob::PlannerPtr MakePlanner(const std::string& name, const ob::SpaceInformationPtr& si) {
  if (name == "RRTConnect") return std::make_shared<og::RRTConnect>(si);
  if (name == "RRT") return std::make_shared<og::RRT>(si);
  if (name == "RRTstar") return std::make_shared<og::RRTstar>(si);
  if (name == "BiTRRT") return std::make_shared<og::BiTRRT>(si);
  if (name == "PRM") return std::make_shared<og::PRM>(si);
  if (name == "KPIECE1") return std::make_shared<og::KPIECE1>(si);
  if (name == "BKPIECE1") return std::make_shared<og::BKPIECE1>(si);
  if (name == "LBKPIECE1") return std::make_shared<og::LBKPIECE1>(si);
  if (name == "EST") return std::make_shared<og::EST>(si);
  if (name == "SBL") return std::make_shared<og::SBL>(si);
  throw std::invalid_argument("unknown planner '" + name + "'");
}

sim::ArmJoints ToJoints(const ob::State* s) {
  const double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
  sim::ArmJoints q;
  for (int k = 0; k < 6; ++k) q[k] = v[k];
  return q;
}

// greedy shortcutting: from each kept waypoint, jump to the farthest one the straight segment reaches
std::vector<sim::ArmJoints> Shortcut(const CollisionChecker& checker, const std::vector<sim::ArmJoints>& path, double step) {
  if (path.size() <= 2) return path;
  std::vector<sim::ArmJoints> out = {path.front()};
  size_t i = 0;
  while (i + 1 < path.size()) {
    size_t j = path.size() - 1;
    while (j > i + 1 && !checker.SegmentValid(path[i], path[j], step)) --j;
    out.push_back(path[j]);
    i = j;
  }
  return out;
}

}  // namespace

std::vector<std::string> PlannerNames() {
  return {"RRTConnect", "RRT", "RRTstar", "BiTRRT", "PRM", "KPIECE1", "BKPIECE1", "LBKPIECE1", "EST", "SBL"};
}

PlannerConfig PlannerConfig::FromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where, "planner", "must be an object");
  PlannerConfig c;
  for (const auto& [key, value] : j.items()) {
    if (key == "planner") {
      if (!value.is_string()) throw InputError(where, "planner.planner", "must be a string");
      c.planner = value.get<std::string>();
      const auto names = PlannerNames();
      if (std::find(names.begin(), names.end(), c.planner) == names.end()) {
        throw InputError(where, "planner.planner", "unknown planner '" + c.planner + "' (valid: " + JoinNames(names) + ")");
      }
    } else if (key == "time_limit_s" || key == "check_step_rad") {
      if (!value.is_number() || value.get<double>() <= 0) throw InputError(where, "planner." + key, "must be a positive number");
      (key == "time_limit_s" ? c.time_limit_s : c.check_step_rad) = value.get<double>();
    } else if (key == "simplify") {
      if (!value.is_boolean()) throw InputError(where, "planner.simplify", "must be true or false");
      c.simplify = value.get<bool>();
    } else {
      throw InputError(where, "planner." + key, "unknown key (valid: planner, time_limit_s, check_step_rad, simplify)");
    }
  }
  return c;
}

nlohmann::json PlannerConfig::ToJson() const {
  return {{"planner", planner}, {"time_limit_s", time_limit_s}, {"check_step_rad", check_step_rad}, {"simplify", simplify}};
}

constexpr auto kPlanStatusNames = MakeEnumTable<PlanStatus>({{PlanStatus::kPlanned, "planned"},
                                                              {PlanStatus::kInvalidStart, "invalid_start"},
                                                              {PlanStatus::kInvalidGoal, "invalid_goal"},
                                                              {PlanStatus::kNoPlan, "no_plan"}});

std::string_view PlanStatusName(PlanStatus status) { return kPlanStatusNames.Name(status); }

PlanResult PlanJointPath(const CollisionChecker& checker, const sim::ArmJoints& start, const sim::ArmJoints& goal,
                         const PlannerConfig& config, uint64_t seed) {
  const auto t0 = std::chrono::steady_clock::now();
  PlanResult result;
  auto finish = [&](PlanStatus status) {
    result.status = status;
    result.plan_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
  };
  if (!checker.Valid(start)) return finish(PlanStatus::kInvalidStart);
  if (!checker.Valid(goal)) return finish(PlanStatus::kInvalidGoal);
  if (checker.SegmentValid(start, goal, config.check_step_rad)) {
    result.path = {start, goal};
    result.direct = true;
    return finish(PlanStatus::kPlanned);
  }

  // OMPL prints every query's progress; only its errors matter here
  ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
  const sim::ArmDescription& arm = checker.kinematics().arm();
  auto space = std::make_shared<ob::RealVectorStateSpace>(6);
  ob::RealVectorBounds bounds(6);
  for (int k = 0; k < 6; ++k) {
    bounds.setLow(k, arm.lower_rad[k]);
    bounds.setHigh(k, arm.upper_rad[k]);
  }
  space->setBounds(bounds);
  const uint32_t local_seed = uint32_t((seed * 0x9E3779B97F4A7C15ull) >> 33) | 1u;
  space->setStateSamplerAllocator([local_seed](const ob::StateSpace* s) { return std::make_shared<SeededSampler>(s, local_seed); });
  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker([&checker](const ob::State* s) { return checker.Valid(ToJoints(s)); });
  si->setStateValidityCheckingResolution(config.check_step_rad / space->getMaximumExtent());
  si->setup();
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  ob::ScopedState<ob::RealVectorStateSpace> from(space), to(space);
  for (int k = 0; k < 6; ++k) from[k] = start[k], to[k] = goal[k];
  pdef->setStartAndGoalStates(from, to);
  ob::PlannerPtr planner = MakePlanner(config.planner, si);
  planner->setProblemDefinition(pdef);
  planner->setup();
  const ob::PlannerStatus solved = planner->solve(config.time_limit_s);
  if (solved != ob::PlannerStatus::EXACT_SOLUTION || !pdef->getSolutionPath()) return finish(PlanStatus::kNoPlan);
  const auto* path = pdef->getSolutionPath()->as<og::PathGeometric>();
  std::vector<sim::ArmJoints> raw;
  for (size_t i = 0; i < path->getStateCount(); ++i) raw.push_back(ToJoints(path->getState(i)));
  raw.front() = start;
  raw.back() = goal;
  result.path = config.simplify ? Shortcut(checker, raw, config.check_step_rad) : raw;
  return finish(PlanStatus::kPlanned);
}

// ---------------------------------------------------------------------------------------------
// time parameterization

namespace {

// the synchronized profile of s in 0..1 over a joint displacement `delta` (per unit of s)
bool Profile(const sim::ArmJoints& delta, const MotionLimits& limits, double* duration, double* accel_time) {
  double v = 1e9, a = 1e9;
  for (int k = 0; k < 6; ++k) {
    const double d = std::abs(delta[k]);
    if (d < 1e-12) continue;
    v = std::min(v, limits.max_velocity[k] / d);
    a = std::min(a, limits.max_acceleration[k] / d);
  }
  if (v >= 1e9) return false;  // no motion
  if (v * v / a >= 1) {        // triangular: never reaches the top speed
    *accel_time = std::sqrt(1 / a);
    *duration = 2 * *accel_time;
  } else {
    *accel_time = v / a;
    *duration = 1 / v + v / a;
  }
  return true;
}

}  // namespace

Trajectory Trajectory::FromPath(const std::vector<sim::ArmJoints>& path, const MotionLimits& limits, Timing timing) {
  if (path.empty()) throw std::invalid_argument("Trajectory::FromPath: empty path");
  if ((limits.max_velocity.array() <= 0).any() || (limits.max_acceleration.array() <= 0).any()) {
    throw std::invalid_argument("Trajectory::FromPath: limits must be positive");
  }
  Trajectory t;
  t.end_ = path.back();
  if (timing == Timing::kThroughWaypoints && path.size() > 2) {
    // one profile along the path's length; per unit of s, each joint moves at most its largest
    // rate over the segments (so no joint exceeds its limits anywhere)
    std::vector<double> length = {0};
    for (size_t i = 0; i + 1 < path.size(); ++i) length.push_back(length.back() + (path[i + 1] - path[i]).norm());
    if (length.back() < 1e-12) return t;
    sim::ArmJoints rate = sim::ArmJoints::Zero();
    for (size_t i = 0; i + 1 < path.size(); ++i) {
      const double ds = (length[i + 1] - length[i]) / length.back();
      if (ds > 1e-12) rate = rate.cwiseMax((path[i + 1] - path[i]).cwiseAbs() / ds);
    }
    Segment s;
    s.from = path.front();
    if (!Profile(rate, limits, &s.duration, &s.accel_time)) return t;
    t.segments_.push_back(s);
    t.through_ = path;
    for (double l : length) t.through_s_.push_back(l / length.back());
    return t;
  }
  double clock = 0;
  for (size_t i = 0; i + 1 < path.size(); ++i) {
    Segment s;
    s.from = path[i];
    s.delta = path[i + 1] - path[i];
    if (!Profile(s.delta, limits, &s.duration, &s.accel_time)) continue;
    s.t0 = clock;
    clock += s.duration;
    t.segments_.push_back(s);
  }
  return t;
}

double Trajectory::duration_s() const { return segments_.empty() ? 0 : segments_.back().t0 + segments_.back().duration; }

sim::ArmJoints Trajectory::AlongPath(double s, sim::ArmJoints* direction) const {
  s = std::clamp(s, 0.0, 1.0);
  size_t i = size_t(std::upper_bound(through_s_.begin(), through_s_.end(), s) - through_s_.begin());
  i = std::clamp<size_t>(i, 1, through_.size() - 1);
  const double span = through_s_[i] - through_s_[i - 1];
  *direction = span > 1e-12 ? sim::ArmJoints((through_[i] - through_[i - 1]) / span) : sim::ArmJoints::Zero();
  return through_[i - 1] + (through_[i] - through_[i - 1]) * (span > 1e-12 ? (s - through_s_[i - 1]) / span : 1.0);
}

void Trajectory::Sample(double t_s, sim::ArmJoints* q, sim::ArmJoints* qd) const {
  if (segments_.empty() || t_s >= duration_s()) {
    *q = end_;
    *qd = sim::ArmJoints::Zero();
    return;
  }
  t_s = std::max(t_s, 0.0);
  auto it = std::upper_bound(segments_.begin(), segments_.end(), t_s, [](double t, const Segment& s) { return t < s.t0; });
  const Segment& s = *(it == segments_.begin() ? it : std::prev(it));
  const double t = t_s - s.t0, T = s.duration, ta = s.accel_time;
  const double a = 1 / (ta * (T - ta));  // the acceleration that covers s = 0..1 with this profile
  double pos, vel;
  if (t < ta) {
    pos = 0.5 * a * t * t, vel = a * t;
  } else if (t < T - ta) {
    pos = 0.5 * a * ta * ta + a * ta * (t - ta), vel = a * ta;
  } else {
    const double r = T - t;
    pos = 1 - 0.5 * a * r * r, vel = a * r;
  }
  if (!through_.empty()) {
    sim::ArmJoints direction;
    *q = AlongPath(pos, &direction);
    *qd = direction * vel;
    return;
  }
  *q = s.from + s.delta * pos;
  *qd = s.delta * vel;
}

}  // namespace hitf::planning
