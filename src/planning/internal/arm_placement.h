// The arm executor's pieces of one placement: its constants, the grasp candidates, the key poses,
// the contact monitor, the job (the object, its target and the others) and the held object's
// geometry. Only executor_arm.cc includes this.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "planning/planning.h"

namespace hitf::planning::internal {

constexpr double kRelease = 0.003;   // the object's bottom above the desk when it is let go
constexpr double kSuctionPress = 0.005;  // how far the cup is pressed past the object's top
constexpr double kGuardStep = 0.002;     // the suction cup's further descent per step where it has not met the object
constexpr double kGuardDepth = 0.016;    // ... and at most (a perceived top may lie this much above the true one)
constexpr double kMinPinchGap = 0.004;   // fingers closer than this hold nothing
constexpr double kPinchTipLow = 0.003;   // the fingertips' lowest height above the desk when pinching
constexpr double kPinchDepth = 0.06;     // how far down a tall object the fingertips reach
constexpr double kTargetNudge = 0.02;     // how far off the target the arm may set an object down to find room for its fingers
constexpr double kReleaseOpening = 0.012;  // how much wider than the object the fingers open to let go at the target
constexpr double kCompactSuctionGap = 0.04;  // the fingers' gap for a suction grasp among tall neighbours (just clear of the cup)
constexpr double kSuctionFingerRoom = 0.01;  // ... and an object at least this much narrower goes between them
constexpr double kSuctionEndMargin = 0.02;   // the cup's centre at least this far in from a long object's end
constexpr double kObstaclePadding = 0.01;    // the others' perceived boxes grown by this much (perception's footprint error)
constexpr double kSetDownFeel = 2.0;         // a force on another object (N) that stops the descent at the target
constexpr double kSetDownShift = 0.012;      // how far the object is shifted away from what it met before going down again
constexpr int kSetDownTries = 3;             // descents at the target, the last one unguarded
constexpr double kSetDownOffset = 0.025;     // the farthest the shifts take the object from its target
constexpr double kPinchFeel = 2.0;           // a force between the open fingers and the object (N) that stops their descent
constexpr double kPinchShift = 0.012;        // how far the grasp moves toward where a fingertip met the object before going down again
constexpr double kPinchWiden = 0.01;         // ... and how much wider the fingers open
constexpr int kPinchTries = 3;               // the fingers' descents to the grasp, the last one unguarded

// where the arm may set an object down near its target: the target first, then rings of offsets
// around it (half kTargetNudge and kTargetNudge, eight directions each)
inline const std::vector<Eigen::Vector2d>& TargetNudges() {
  static const std::vector<Eigen::Vector2d> nudges = [] {
    std::vector<Eigen::Vector2d> n = {Eigen::Vector2d::Zero()};
    for (double r : {0.5 * kTargetNudge, kTargetNudge}) {
      for (int k = 0; k < 8; ++k) n.emplace_back(r * std::cos(k * M_PI / 4), r * std::sin(k * M_PI / 4));
    }
    return n;
  }();
  return nudges;
}

// one way to take the object: pinch or suction, the gap the fingers open to, the tool's turn
// about the vertical from the object's closing direction (a pinch has two; the cup any) and, for
// the cup, how far along the object's long side from its centre it takes hold
struct GraspCandidate {
  bool pinch = false;
  double gap_m = 0;
  double yaw_offset_rad = 0;
  double along_m = 0;
};

struct KeyPoses {
  sim::ArmJoints pregrasp, grasp, lift, preplace, place;
  double closing_yaw = 0;  // the fingers' closing direction at the grasp
};

// the largest force the arm or the object it moves puts on any other object
struct Monitor {
  std::string target;
  std::string stage = "picking it up";  // what the arm is doing
  double max_force_n = 0;
  std::string max_object, max_stage;
  double felt_n = 0;                                // the last step's largest such force (what a wrist sensor feels)
  Eigen::Vector2d felt_at_xy = Eigen::Vector2d::Zero();  // where it acts, in the desk plane
  double felt_target_n = 0;                               // the last step's largest force between the arm and the target
  Eigen::Vector2d felt_target_at_xy = Eigen::Vector2d::Zero();
  void Watch(const sim::World& world, const std::vector<std::string>& objects) {
    felt_n = felt_target_n = 0;
    for (const auto& c : world.Contacts(0.5)) {
      if (((c.a == "arm" && c.b == target) || (c.b == "arm" && c.a == target)) && c.normal_force_n > felt_target_n) {
        felt_target_n = c.normal_force_n, felt_target_at_xy = c.position_world_m.head<2>();
      }
      // a force on another object from the arm or from the object being moved
      const bool a_other = c.a != target && std::find(objects.begin(), objects.end(), c.a) != objects.end();
      const bool b_other = c.b != target && std::find(objects.begin(), objects.end(), c.b) != objects.end();
      const bool a_mover = c.a == "arm" || c.a == target, b_mover = c.b == "arm" || c.b == target;
      if ((a_other && b_mover) || (b_other && a_mover)) {
        if (c.normal_force_n > felt_n) felt_n = c.normal_force_n, felt_at_xy = c.position_world_m.head<2>();
        if (c.normal_force_n > max_force_n) max_force_n = c.normal_force_n, max_object = a_other ? c.a : c.b, max_stage = stage;
      }
    }
  }
};

// one attempt's object, its target and the others around it, shared by the attempt's stages
struct Job {
  const PlaceRequest& request;
  const SeenObject& seen;
  const geometry::Desk& desk;
  const geometry::Footprint& from;
  geometry::Footprint to;  // the footprint at the target
  std::vector<std::pair<std::string, geometry::Footprint>> others;  // the other objects' footprints
  double tallest = 0;  // the tallest other object's height
  double narrow = 0, h = 0, closing = 0, rise = 0, turn = 0;  // the grasp's geometry
  std::vector<GraspCandidate> candidates;  // in the order they are tried
  std::vector<SeenObject> scene;  // the other objects as obstacles
  std::vector<SeenObject> with_target;  // and the object itself
};

// the grasp chosen: its key poses, pinch or suction, the gaps it opens to and where it places
struct Grasp {
  KeyPoses keys;
  bool pinch = false;
  double grasp_z = 0, open_gap = 0, release_gap = 0;
  Eigen::Vector2d grasp_xy;  // where the tool takes hold
  Eigen::Vector2d place_xy;  // where the footprint's centre goes
};

// the grasp search's result: the grasp, or why there is none
struct GraspSearch {
  std::optional<Grasp> grasp;
  bool picked = false;  // some candidate could take the object where it stands
  size_t index = 0;     // the candidate chosen
  std::string why_not = "no joint solution for a top-down grasp at the object or at the target";
  ExecutionStatus why_status = ExecutionStatus::kNoIk;
};

// what the motions of one attempt share
struct Run {
  sim::World& world;
  const sim::ArmKinematics& kin;
  CollisionChecker& checker;
  const Job& job;
  const Grasp& grasp;
  const HeldObject held;
  ExecutionOutcome& out;
};

// the pick side of one grasp candidate, which does not depend on the target: its key poses up to
// the lift (none without a joint solution) and what the tool hits at the grasp
struct PickSolution {
  std::optional<KeyPoses> keys;
  std::optional<std::string> hit;
};

// pick solutions by every input their IK and collision check read, bit for bit (the object, the
// grasp, the arm's posture and base, the desk, the scene): the dry run asks about many spots of
// one scene, and a hit returns exactly what solving again would
class PickCache {
 public:
  static std::string KeyOf(const Job& job, const GraspCandidate& c, const Eigen::Vector2d& grasp_xy, double z, const sim::ArmJoints& arm_at,
                           const Eigen::Vector3d& base) {
    std::string key = job.request.object;
    auto put = [&key](double v) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "|%a", v);
      key += buf;
    };
    for (double v : {grasp_xy.x(), grasp_xy.y(), z, job.rise, job.closing + c.yaw_offset_rad, c.gap_m, job.desk.top_z_m, job.desk.center_xy_m.x(), job.desk.center_xy_m.y(), job.desk.size_xy_m.x(), job.desk.size_xy_m.y()}) put(v);
    for (int i = 0; i < arm_at.size(); ++i) put(arm_at[i]);
    for (int i = 0; i < 3; ++i) put(base[i]);
    for (const SeenObject& o : job.with_target) {
      key += "|" + o.name;
      const geometry::Footprint& f = o.footprint;
      for (double v : {f.center_xy_m.x(), f.center_xy_m.y(), f.yaw_rad, f.half_extents_m.x(), f.half_extents_m.y(), o.height_m}) put(v);
    }
    return key;
  }
  const PickSolution* Find(const std::string& key) const {
    const auto it = map_.find(key);
    return it == map_.end() ? nullptr : &it->second;
  }
  const PickSolution& Store(std::string key, PickSolution solution) {
    if (map_.size() >= kMaxEntries) map_.clear();
    return map_.insert_or_assign(std::move(key), std::move(solution)).first->second;
  }

 private:
  static constexpr size_t kMaxEntries = 4096;
  std::unordered_map<std::string, PickSolution> map_;
};

// the footprint at the target: the requested yaw, long side along the requested long side
inline geometry::Footprint TargetFootprint(const geometry::Footprint& from, const PlaceRequest& request) {
  geometry::Footprint to = from;
  to.center_xy_m = request.target_xy_m;
  to.yaw_rad = request.yaw_rad;
  if (request.half_extents_m) {
    const bool long_x = from.half_extents_m.x() >= from.half_extents_m.y();
    const bool want_long_x = request.half_extents_m->x() >= request.half_extents_m->y();
    if (long_x != want_long_x) to.yaw_rad += M_PI / 2;
  }
  return to;
}

// the footprint's long side as a unit vector in the desk plane
inline Eigen::Vector2d LongSide(const geometry::Footprint& f) {
  const double yaw = f.half_extents_m.x() >= f.half_extents_m.y() ? f.yaw_rad : f.yaw_rad + M_PI / 2;
  return {std::cos(yaw), std::sin(yaw)};
}

// where the tool takes hold of a footprint for a grasp `along_m` from its centre along its long
// side, after the object has turned by `turn_rad`
inline Eigen::Vector2d HoldPoint(const geometry::Footprint& from, const Eigen::Vector2d& center_xy_m, double along_m, double turn_rad) {
  return center_xy_m + along_m * (Eigen::Rotation2Dd(turn_rad) * LongSide(from));
}

// the held object's box in the tool frame, fixed by the grasp (the tool at `grasp_xy` and `z`)
inline HeldObject HeldAt(const Job& job, const Eigen::Vector2d& grasp_xy, double z, double closing_yaw) {
  const geometry::Footprint& from = job.from;
  const double h = job.h;
  HeldObject held;
  held.name = job.request.object;
  held.half_extents_m = {from.half_extents_m.x(), from.half_extents_m.y(), h / 2};
  const Eigen::Isometry3d tool_at_grasp = TopDownTool({grasp_xy.x(), grasp_xy.y(), z}, closing_yaw);
  Eigen::Isometry3d box = Eigen::Isometry3d::Identity();
  box.linear() = Eigen::AngleAxisd(from.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  box.translation() = Eigen::Vector3d(from.center_xy_m.x(), from.center_xy_m.y(), job.desk.top_z_m + h / 2);
  held.box_in_tool = tool_at_grasp.inverse() * box;
  return held;
}

}  // namespace hitf::planning::internal
