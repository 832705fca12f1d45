// hitf_planning: carrying out a placement. An Executor moves one object to a target on the desk
// and reports what happened as a value. Backends: kinematic (places the object directly and lets
// physics settle). The MuJoCo arm with IK and collision-checked planning drops in behind the
// same interface.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "sim/sim.h"

namespace hitf::planning {

/// Where to put an object (world frame, on the desk top): its footprint's centre and orientation.
/// With `half_extents_m` (the footprint as perceived), the yaw is that of the footprint's x axis
/// and the executor turns the object so that its long side lies along the footprint's long side;
/// without, `yaw_rad` is the object's own yaw.
struct PlaceRequest {
  std::string object;
  Eigen::Vector2d target_xy_m = Eigen::Vector2d::Zero();  // where the footprint's centre goes
  double yaw_rad = 0;
  std::optional<Eigen::Vector2d> half_extents_m;
};

/// How a placement ended. Anything but kPlaced leaves the object where it was, except
/// kFellOver and kMissedTarget, where it is wherever physics left it.
enum class ExecutionStatus { kPlaced, kTargetOccupied, kOffDesk, kOutsideWorkspace, kFellOver, kMissedTarget, kUnknownObject };
std::string_view ExecutionStatusName(ExecutionStatus status);

struct ExecutionOutcome {
  ExecutionStatus status = ExecutionStatus::kPlaced;
  std::string detail;         // e.g. which object occupies the target
  sim::ObjectState final_state;  // the object after the attempt
  double sim_time_s = 0;      // simulated time the attempt took
  bool ok() const { return status == ExecutionStatus::kPlaced; }
};

/// Soft bounds of what the robot may do.
struct ExecutorConfig {
  double workspace_margin_m = 0.02;   // targets closer than this (plus the object's radius) to the desk edge are refused
  double clearance_m = 0.005;         // free space required between footprints
  double settle_s = 0.4;              // physics time after placing
  double max_target_error_m = 0.03;   // farther than this from the target after settling: missed
};

/// An execution backend. Place never throws for what the scene does; one thread at a time.
class Executor {
 public:
  virtual ~Executor() = default;
  virtual std::string_view name() const = 0;
  virtual ExecutionOutcome Place(sim::World& world, const PlaceRequest& request) = 0;
};

/// Backend names, default first.
std::vector<std::string> ExecutorBackendNames();
/// Builds a backend by name; InputError naming the valid ones otherwise.
std::unique_ptr<Executor> MakeExecutor(std::string_view name, const ExecutorConfig& config = {});

}  // namespace hitf::planning
