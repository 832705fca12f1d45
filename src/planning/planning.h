// hitf_planning: carrying out a placement, and everything the arm needs for it.
//
//   SolveIk            damped least squares on MuJoCo's Jacobians, joint limits, preferred posture
//   CollisionChecker   FCL: the arm's links, gripper and held object against the desk and objects
//   PlanJointPath      OMPL (RRTConnect by default) in joint space + shortcutting
//   Trajectory         time parameterization within velocity and acceleration limits
//   Calibrate          camera -> robot base from a marker seen in the desk camera's depth (Umeyama)
//   Executor           one placement, as a value: `arm` (pick-and-place through MuJoCo dynamics)
//                      or `kinematic` (puts the object at the target directly)
//
// This is the only module that includes OMPL and FCL headers (in its .cc files). Frames: world
// (z up, metres) unless a name says otherwise. Threading: every object here is used from one
// thread at a time.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json_fwd.hpp>

#include "sim/sim.h"

namespace hitf::planning {

// ---------------------------------------------------------------------------------------------
// Placement requests and outcomes

/// An object as the robot believes it is: its footprint on the desk and its height above the
/// desk top (from perception, or from ground truth where a caller isolates the arm).
struct SeenObject {
  std::string name;
  geometry::Footprint footprint;
  double height_m = 0;
};

/// The robot's view of an object from the world's ground truth (the library's box at the object's
/// true pose): for isolating the arm from perception in studies, tests and `hitf pick-place`.
SeenObject SeenFromTruth(const sim::World& world, std::string_view object);
/// SeenFromTruth for every object on the desk except `except`.
std::vector<SeenObject> SeenOthersFromTruth(const sim::World& world, std::string_view except);

/// Where to put an object (world frame, on the desk top): its footprint's centre and orientation.
/// With `half_extents_m` (the footprint as perceived), the yaw is that of the footprint's x axis
/// and the object is turned so that its long side lies along the footprint's long side; without,
/// `yaw_rad` is the object's own yaw (kinematic) or its footprint's yaw (arm).
struct PlaceRequest {
  std::string object;
  Eigen::Vector2d target_xy_m = Eigen::Vector2d::Zero();  // where the footprint's centre goes
  double yaw_rad = 0;
  std::optional<Eigen::Vector2d> half_extents_m;
  /// Where the object is believed to be (the arm needs it; the kinematic executor ignores it).
  std::optional<SeenObject> seen;
  /// The other objects believed on the desk: obstacles for the arm, and what makes a target taken.
  std::vector<SeenObject> obstacles;
};

/// How a placement ended. kPlaced, kMissedTarget, kFellOver, kDropped and kCollision leave the
/// object wherever physics left it; the refusals (off desk, outside workspace, target occupied,
/// unknown/unseen object, no IK, no plan) leave it untouched; kGraspFailed may have nudged it.
enum class ExecutionStatus {
  kPlaced, kTargetOccupied, kOffDesk, kOutsideWorkspace, kFellOver, kMissedTarget, kUnknownObject,
  kNotSeen, kNoIk, kNoPlan, kGraspFailed, kDropped, kCollision
};
std::string_view ExecutionStatusName(ExecutionStatus status);
/// Every status, in declaration order (for tables).
std::vector<ExecutionStatus> AllExecutionStatuses();
/// True for outcomes after which the object may have moved (the rater judges where it rests).
bool ObjectMayHaveMoved(ExecutionStatus status);

struct ExecutionOutcome {
  ExecutionStatus status = ExecutionStatus::kPlaced;
  std::string detail;            // e.g. which object occupies the target
  sim::ObjectState final_state;  // the object after the attempt
  double sim_time_s = 0;         // simulated time the attempt took
  double wall_s = 0;             // wall clock of the whole attempt
  double plan_time_s = 0;        // wall clock spent in IK and motion planning
  int plans = 0;                 // motion plans made
  int attempts = 0;              // grasp attempts (arm)
  std::string grasp;             // "pinch" | "suction" | "" (kinematic)
  double position_error_m = 0;   // final footprint centre vs target
  double yaw_error_deg = 0;      // final footprint yaw vs target (mod 180)
  double max_contact_force_n = 0;  // largest force the arm or the held object put on another object
  std::string contact_object;      // ... and which
  bool ok() const { return status == ExecutionStatus::kPlaced; }
  nlohmann::json ToJson() const;
};

// ---------------------------------------------------------------------------------------------
// Inverse kinematics

struct IkOptions {
  int max_iterations = 200;
  double damping = 0.02;            // λ of damped least squares
  double position_tolerance_m = 5e-4;
  double angle_tolerance_rad = 2e-3;
  double max_step_rad = 0.25;       // per iteration and joint
  double posture_gain = 0.05;       // null-space pull toward the preferred posture
  int restarts = 4;                 // extra seeds (deterministic perturbations of the preferred posture)
};

enum class IkStatus { kSolved, kNoIk };

struct IkResult {
  IkStatus status = IkStatus::kNoIk;
  sim::ArmJoints q = sim::ArmJoints::Zero();
  double position_error_m = 0, angle_error_rad = 0;
  bool ok() const { return status == IkStatus::kSolved; }
};

/// Solves for joint angles that put the tool frame at `tool_world`, within the joint limits,
/// starting from `seed` and then from perturbations of `preferred`; of the solutions found, the one
/// closest to `preferred` wins. kNoIk when no start converges.
IkResult SolveIk(const sim::ArmKinematics& kinematics, const Eigen::Isometry3d& tool_world, const sim::ArmJoints& seed,
                 const sim::ArmJoints& preferred, const IkOptions& options = {});
/// The arm's preferred posture for top-down work over `xy_m` (world frame): turned toward it,
/// elbow up, wrist down. IK's seed and null-space target.
sim::ArmJoints ReadyPosture(const sim::World& world, const Eigen::Vector2d& xy_m);
/// A top-down tool frame at `point_world`: z straight down, the fingers closing along the
/// horizontal direction at `closing_yaw_rad`.
Eigen::Isometry3d TopDownTool(const Eigen::Vector3d& point_world, double closing_yaw_rad);

// ---------------------------------------------------------------------------------------------
// Collision checking

/// A box obstacle standing on the desk top (a SeenObject, padded).
struct HeldObject {
  std::string name;
  Eigen::Isometry3d box_in_tool = Eigen::Isometry3d::Identity();  // the object's box centre in the tool frame
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Zero();
};

/// Checks arm configurations against a planning scene: the desk top and the room's fixed boxes,
/// the obstacles as boxes from their footprints and heights (padded), and the held object, all
/// with FCL. Objects named in `allowed` may touch (the object being grasped).
class CollisionChecker {
 public:
  CollisionChecker(const sim::ArmKinematics& kinematics, const sim::Desk& desk, double padding_m = 0.005);
  ~CollisionChecker();
  CollisionChecker(CollisionChecker&&) noexcept;
  CollisionChecker& operator=(CollisionChecker&&) noexcept;

  void SetObstacles(const std::vector<SeenObject>& obstacles);
  void SetHeld(std::optional<HeldObject> held);
  void SetGripperGap(double gap_m);
  /// Names that may touch the arm ("desk" for the desk top); the held object never collides with
  /// what it was lifted from while it is allowed.
  void SetAllowed(std::vector<std::string> names);
  /// True if `q` is within the joint limits and nothing but the allowed touches.
  bool Valid(const sim::ArmJoints& q) const;
  /// The first collision at `q` as "arm part / obstacle", or std::nullopt.
  std::optional<std::string> FirstCollision(const sim::ArmJoints& q) const;
  /// Valid along the straight joint-space segment, checked every `step_rad` (max-norm).
  bool SegmentValid(const sim::ArmJoints& a, const sim::ArmJoints& b, double step_rad = 0.02) const;
  const sim::ArmKinematics& kinematics() const;
  uint64_t checks() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// ---------------------------------------------------------------------------------------------
// Motion planning and time parameterization

struct PlannerConfig {
  std::string planner = "RRTConnect";  // one of PlannerNames()
  double time_limit_s = 0.5;            // per query
  double check_step_rad = 0.02;         // collision-check spacing along motions (max-norm)
  bool simplify = true;                 // shortcut the planner's path
  /// Rejects unknown keys and bad values with InputError naming `where` and the field.
  static PlannerConfig FromJson(const nlohmann::json& j, const std::string& where);
  nlohmann::json ToJson() const;
};

/// The OMPL geometric planners `planner` may name.
std::vector<std::string> PlannerNames();

enum class PlanStatus { kPlanned, kInvalidStart, kInvalidGoal, kNoPlan };
std::string_view PlanStatusName(PlanStatus status);

struct PlanResult {
  PlanStatus status = PlanStatus::kNoPlan;
  std::vector<sim::ArmJoints> path;  // start ... goal, every segment collision-free
  double plan_time_s = 0;
  bool direct = false;  // the straight segment was free: no planner needed
  bool ok() const { return status == PlanStatus::kPlanned; }
};

/// Plans a collision-free joint path from `start` to `goal`: the straight segment if it is free,
/// else the configured OMPL planner, seeded by `seed` (the same seed and scene give the same path),
/// then greedy shortcutting.
PlanResult PlanJointPath(const CollisionChecker& checker, const sim::ArmJoints& start, const sim::ArmJoints& goal,
                         const PlannerConfig& config, uint64_t seed);

/// Per-joint velocity and acceleration limits (rad/s, rad/s²).
struct MotionLimits {
  sim::ArmJoints max_velocity = (sim::ArmJoints() << 2.0, 1.6, 2.0, 3.0, 3.0, 3.0).finished();
  sim::ArmJoints max_acceleration = (sim::ArmJoints() << 4.0, 3.5, 4.0, 6.0, 6.0, 6.0).finished();
};

/// A path timed so that every joint stays within its limits, as synchronized trapezoidal (or
/// triangular) profiles that start and end at rest: one per segment (kStopAtWaypoints, for sparse
/// planner paths with corners), or one along the whole path (kThroughWaypoints, for densely
/// sampled smooth paths such as straight tool lines, where the direction turns little between
/// waypoints; the speed bound is the tightest over all segments).
class Trajectory {
 public:
  enum class Timing { kStopAtWaypoints, kThroughWaypoints };
  Trajectory() = default;
  /// std::invalid_argument for an empty path or non-positive limits.
  static Trajectory FromPath(const std::vector<sim::ArmJoints>& path, const MotionLimits& limits,
                             Timing timing = Timing::kStopAtWaypoints);
  double duration_s() const;
  /// The position and velocity at time `t_s` (clamped to 0 .. duration).
  void Sample(double t_s, sim::ArmJoints* q, sim::ArmJoints* qd) const;

 private:
  struct Segment {
    sim::ArmJoints from, delta;
    double t0 = 0, duration = 0, accel_time = 0;  // the profile of s in 0..1
  };
  /// The position along `through_` at path fraction s in 0..1 (kThroughWaypoints).
  sim::ArmJoints AlongPath(double s, sim::ArmJoints* direction) const;
  std::vector<Segment> segments_;
  std::vector<sim::ArmJoints> through_;  // kThroughWaypoints: the path, timed by segments_[0]
  std::vector<double> through_s_;        // its waypoints' path fractions
  sim::ArmJoints end_ = sim::ArmJoints::Zero();
};

// ---------------------------------------------------------------------------------------------
// Calibration

struct CalibrationOptions {
  int poses = 20;               // arm poses that show the marker (up to 4x as many are tried)
  double noise_m = 0.001;       // Gaussian noise (per axis) added to each observed marker centre
  uint64_t seed = 1;            // poses and noise
  std::string camera = "desk_rgbd";
  double settle_s = 0.5;        // still time at each pose before looking
};

/// The camera -> robot base transform fitted from marker correspondences, with its error against
/// the world's ground truth (for reporting only; the fit never sees it).
struct CalibrationResult {
  Eigen::Isometry3d base_T_camera = Eigen::Isometry3d::Identity();   // fitted: x_base = T * x_camera
  Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();  // fitted, through the arm's known mounting
  int poses_tried = 0, poses_used = 0;
  double rms_residual_m = 0;                        // of the fit over the correspondences
  double translation_error_m = 0, rotation_error_deg = 0;  // against ground truth
  double sim_time_s = 0, wall_s = 0;
  nlohmann::json ToJson() const;
};

/// x_to = T * x_from in the least-squares sense (Umeyama, without scale). std::invalid_argument
/// for fewer than 3 pairs or different counts.
Eigen::Isometry3d FitRigidTransform(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to);

/// The marker's centre in the camera frame from one RGB-D frame: the magenta pixels, deprojected,
/// with a sphere of the marker's radius fitted to them. std::nullopt if too few pixels show it.
std::optional<Eigen::Vector3d> ObserveMarker(const sim::Frame& frame, double marker_radius_m);

/// Moves the arm through `poses` reachable poses over the desk (planned and executed through
/// dynamics), observes the marker in `options.camera`'s depth at each, and fits camera -> base.
/// Throws std::runtime_error if fewer than 4 poses show the marker.
CalibrationResult Calibrate(sim::World& world, sim::Renderer& renderer, const CalibrationOptions& options = {});

// ---------------------------------------------------------------------------------------------
// Executors

/// Soft bounds of what the robot may do, and how the arm executes.
struct ExecutorConfig {
  double workspace_margin_m = 0.02;   // targets closer than this (plus the object's radius) to the desk edge are refused
  double clearance_m = 0.005;         // free space required between footprints
  double settle_s = 0.4;              // physics time after placing
  double max_target_error_m = 0.03;   // farther than this from the target after settling: missed
  // the arm
  PlannerConfig planner;
  MotionLimits limits;
  IkOptions ik;
  double approach_height_m = 0.08;    // pre-grasp / pre-place height above the grasp / place pose
  double lift_clearance_m = 0.03;     // the held object's bottom above the tallest obstacle in transit
  double grip_force_n = 18;           // finger force limit when pinching
  double max_pinch_width_m = 0.09;    // wider footprints (at their narrow side) are taken by suction
  double min_pinch_height_m = 0.015;  // flatter objects (and thin rollers: pencils) are taken by suction
  std::string grasp = "auto";         // "auto" (pinch where it may hold, else suction) | "pinch" | "suction"
  double contact_force_limit_n = 5;   // a larger force on another object counts as a collision
  int max_attempts = 2;               // grasp attempts
  uint64_t seed = 0;                  // OMPL's seed (the episode's)
};

/// Why a placement cannot be carried out as asked (what Place would answer without trying).
struct Infeasibility {
  ExecutionStatus status = ExecutionStatus::kNoIk;
  std::string detail;
  bool at_grasp = false;  // the object cannot be taken where it stands: no other target would do
};

/// An execution backend. Place never throws for what the scene does; one thread at a time.
class Executor {
 public:
  virtual ~Executor() = default;
  virtual std::string_view name() const = 0;
  virtual ExecutionOutcome Place(sim::World& world, const PlaceRequest& request) = 0;
  /// Whether `request` could be carried out, judged from the request alone (the object as seen,
  /// the obstacles as seen) and the arm's own state, moving nothing: the refusals Place gives (off
  /// the desk, outside the workspace, target taken) and, for the arm, a joint solution for every
  /// key pose of a pinch or a suction grasp and room for the fingers at the grasp and at the
  /// target. std::nullopt where it could. `request.object` need not name a world object.
  virtual std::optional<Infeasibility> Check(const sim::World& world, const PlaceRequest& request) = 0;
  /// Calls `observer` every `period_s` of simulated time while executing (videos).
  void SetObserver(std::function<void(const sim::World&)> observer, double period_s);

 protected:
  /// Steps the world `steps` times, calling the observer on its period.
  void StepObserved(sim::World& world, int steps);

 private:
  std::function<void(const sim::World&)> observer_;
  double observer_period_s_ = 0, next_observation_s_ = 0;
};

/// Backend names, default first.
std::vector<std::string> ExecutorBackendNames();
/// The default backend's name ("arm").
std::string DefaultExecutorBackend();
/// Builds a backend by name; InputError naming the valid ones otherwise.
std::unique_ptr<Executor> MakeExecutor(std::string_view name, const ExecutorConfig& config = {});
/// Whether the named executor acts through the desk camera's calibrated pose (the arm; the
/// kinematic executor sets poses from the truth); InputError for an unknown name.
bool ExecutorNeedsCalibration(std::string_view name);

}  // namespace hitf::planning
