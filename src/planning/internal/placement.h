// Shared by the executors: the refusals every executor makes before moving anything.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "planning/planning.h"

namespace hitf::planning::internal {

/// Why a target is refused, if it is: off the desk, too near its edge, or taken by one of
/// `others` (names with footprints). `at_target` is the object's footprint at the target.
std::optional<std::pair<ExecutionStatus, std::string>> RefuseTarget(const geometry::Desk& desk,
                                                                    const geometry::Footprint& at_target,
                                                                    const std::vector<std::pair<std::string, geometry::Footprint>>& others,
                                                                    const ExecutorConfig& config);

/// The difference between two footprint yaws modulo a half turn, in [-pi/2, pi/2).
double HalfTurnDifference(double to_rad, double from_rad);

/// Fills the outcome's final state, position and yaw errors, and fell-over / missed checks for a
/// footprint that should have its centre at `target_xy_m` with yaw `target_yaw_rad` (mod 180°).
void JudgeRest(const sim::World& world, const std::string& object, const Eigen::Vector2d& target_xy_m, double target_yaw_rad,
               const ExecutorConfig& config, ExecutionOutcome* out);

}  // namespace hitf::planning::internal
