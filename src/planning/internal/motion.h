// Shared by the arm executor and calibration: following a joint path through dynamics, and
// straight tool-space lines.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "planning/planning.h"

namespace hitf::planning::internal {

/// Times `path` within `limits`, feeds it to the joint servos step by step (calling `step`, which
/// must advance the world by one timestep), then lets the servos converge at the end (at most 1 s).
/// Where `stop` is given and answers true after a step, the arm is held where it is and the
/// function returns false.
bool FollowPath(sim::World& world, const std::vector<sim::ArmJoints>& path, const MotionLimits& limits,
                const std::function<void()>& step, Trajectory::Timing timing = Trajectory::Timing::kStopAtWaypoints,
                const std::function<bool()>& stop = nullptr);

/// Joint waypoints for a straight tool-space line from a to b: IK every centimetre, seeded along
/// the way (where a step has no solution, straight on to b, a pose known good).
std::vector<sim::ArmJoints> StraightPath(const sim::ArmKinematics& kin, const sim::ArmJoints& a, const sim::ArmJoints& b, const IkOptions& ik);

/// Whether a joint path is free of collisions (each segment checked every `check_step_rad`);
/// where not, what it hits in `blocked`.
bool PathClear(const CollisionChecker& checker, const std::vector<sim::ArmJoints>& path, double check_step_rad, std::string* blocked);

}  // namespace hitf::planning::internal
