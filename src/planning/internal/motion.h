// Shared by the arm executor and calibration: following a joint path through dynamics.
#pragma once

#include <functional>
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

}  // namespace hitf::planning::internal
