// The arm executor: a top-down pick-and-place through MuJoCo dynamics. IK for every key pose,
// collision-checked plans for the free moves, straight descents and lifts, a pinch (friction
// between the fingers) or the suction cup, and the outcome as a value.
#include <algorithm>
#include <chrono>
#include <cmath>

#include "planning/internal/arm_placement.h"
#include "planning/internal/motion.h"
#include "planning/internal/placement.h"

namespace hitf::planning {
namespace {

using namespace internal;  // the placement's pieces (arm_placement.h)

class ArmExecutor : public Executor {
 public:
  explicit ArmExecutor(ExecutorConfig config) : config_(std::move(config)) {}
  std::string_view name() const override { return "arm"; }

  ExecutionOutcome Place(sim::World& world, const PlaceRequest& request) override {
    const auto wall0 = std::chrono::steady_clock::now();
    const double sim0 = world.time_s();
    ExecutionOutcome out = Attempt(world, request);
    out.sim_time_s = world.time_s() - sim0;
    out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    return out;
  }

  std::optional<Infeasibility> Check(const sim::World& world, const PlaceRequest& request) override {
    if (!request.seen) return Infeasibility{ExecutionStatus::kNotSeen, "the arm needs to know where '" + request.object + "' is"};
    Job job = MakeJob(world, request);
    if (auto refusal = internal::RefuseTarget(job.desk, job.to, job.others, config_)) return Infeasibility{refusal->first, refusal->second};
    const sim::ArmKinematics& kin = KinematicsOf(world);
    CollisionChecker checker(kin, job.desk, kObstaclePadding);
    const GraspSearch search = ChooseGrasp(world, kin, checker, job);
    if (!search.grasp) return Infeasibility{search.why_status, search.why_not, !search.picked};
    return std::nullopt;
  }

 private:
  // the arm's kinematics for `world`, made once per world (making them allocates a whole mjData)
  const sim::ArmKinematics& KinematicsOf(const sim::World& world) {
    if (!kin_ || kin_serial_ != world.serial()) {
      kin_.emplace(world);
      kin_serial_ = world.serial();
    }
    return *kin_;
  }

  // the object, its target and the others around it, with the grasp's geometry sized up
  Job MakeJob(const sim::World& world, const PlaceRequest& request) const {
    const SeenObject& seen = *request.seen;
    Job job{request, seen, world.manifest().desk, seen.footprint, TargetFootprint(seen.footprint, request)};
    for (const auto& o : request.obstacles) {
      if (o.name == request.object) continue;
      job.others.emplace_back(o.name, o.footprint);
      job.tallest = std::max(job.tallest, o.height_m);
    }
    SizeUpGrasp(world.arm(), &job);
    job.scene = request.obstacles;
    job.scene.erase(std::remove_if(job.scene.begin(), job.scene.end(), [&](const SeenObject& o) { return o.name == request.object; }),
                    job.scene.end());
    job.with_target = job.scene;
    job.with_target.push_back(seen);
    return job;
  }

  ExecutionOutcome Attempt(sim::World& world, const PlaceRequest& request) {
    ExecutionOutcome out;
    const auto names = world.ObjectNames();
    if (std::find(names.begin(), names.end(), request.object) == names.end()) {
      out.status = ExecutionStatus::kUnknownObject;
      out.detail = "no object '" + request.object + "' in the scene";
      return out;
    }
    out.final_state = world.ObjectStateOf(request.object);
    if (!request.seen) {
      out.status = ExecutionStatus::kNotSeen;
      out.detail = "the arm needs to know where '" + request.object + "' is";
      return out;
    }
    Job job = MakeJob(world, request);
    if (auto refusal = internal::RefuseTarget(job.desk, job.to, job.others, config_)) {
      out.status = refusal->first;
      out.detail = refusal->second;
      return out;
    }
    const sim::ArmKinematics& kin = KinematicsOf(world);
    CollisionChecker checker(kin, job.desk, kObstaclePadding);

    // a grasp that holds nothing is tried once more with the other kind (the cup where the
    // fingers closed on nothing, the fingers where the cup did not seal)
    std::optional<ExecutionOutcome> failed;
    for (size_t first = 0;;) {
      const auto t_ik = std::chrono::steady_clock::now();
      const GraspSearch search = ChooseGrasp(world, kin, checker, job, first);
      checker.SetAllowed({});
      out.plan_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_ik).count();
      if (!search.grasp) {
        if (failed) return *failed;
        out.status = search.why_status;
        out.detail = search.why_not;
        return out;
      }
      out.grasp = search.grasp->pinch ? "pinch" : "suction";
      Run run{world, kin, checker, job, *search.grasp, HeldAt(job, search.grasp->grasp_xy, search.grasp->grasp_z, search.grasp->keys.closing_yaw), out};
      ExecutionOutcome result = Execute(run, names);
      if (result.status != ExecutionStatus::kGraspFailed || failed) return result;
      failed = result;
      first = job.candidates.size();
      for (size_t i = search.index + 1; i < job.candidates.size(); ++i) {
        if (job.candidates[i].pinch != search.grasp->pinch) {
          first = i;
          break;
        }
      }
    }
  }

  // the grasp's geometry, and its candidates: pinch across the narrow side (either of the
  // gripper's two symmetric yaws), or suction on the top with the fingers wide open, then closed
  // to just clear the cup (closed first for an object that fits between them; four yaws each, for
  // a neighbour in the way); a long object also near
  // either end, where the wrist keeps away from what stands beside its middle. Pinch goes first.
  void SizeUpGrasp(const sim::ArmDescription& arm, Job* job) const {
    const geometry::Footprint& from = job->from;
    job->narrow = 2 * from.half_extents_m.minCoeff();
    job->h = std::max(job->seen.height_m, 0.002);
    job->closing = from.half_extents_m.x() <= from.half_extents_m.y() ? from.yaw_rad : from.yaw_rad + M_PI / 2;
    job->rise = std::max(config_.approach_height_m, job->tallest + config_.lift_clearance_m + kRelease);
    job->turn = internal::HalfTurnDifference(job->to.yaw_rad, from.yaw_rad);
    const bool may_pinch = job->narrow <= config_.max_pinch_width_m && job->h >= config_.min_pinch_height_m;
    if (config_.grasp == "pinch" || (config_.grasp == "auto" && may_pinch)) {
      for (double flip : {0.0, M_PI}) job->candidates.push_back({true, std::min(arm.gripper_max_gap_m, job->narrow + 0.03), flip});
    }
    if (config_.grasp == "suction" || config_.grasp == "auto") {
      const double reach = from.half_extents_m.maxCoeff() - kSuctionEndMargin;
      std::vector<double> along = {0.0};
      if (reach > 2 * kSuctionEndMargin) along.insert(along.end(), {reach, -reach});
      // an object narrower than the closed fingers' gap goes between them: closed first
      const bool between = job->narrow + kSuctionFingerRoom <= kCompactSuctionGap;
      for (double gap : {between ? kCompactSuctionGap : arm.gripper_max_gap_m, between ? arm.gripper_max_gap_m : kCompactSuctionGap}) {
        for (double a : along) {
          for (double turn : {0.0, M_PI, M_PI / 2, -M_PI / 2}) job->candidates.push_back({false, gap, turn, a});
        }
      }
    }
  }

  // the first candidate from `first` on with a joint solution for every key pose, a free grasp
  // pose and room for the fingers at the target
  GraspSearch ChooseGrasp(const sim::World& world, const sim::ArmKinematics& kin, CollisionChecker& checker, const Job& job,
                          size_t first = 0) const {
    const sim::ArmDescription& arm = world.arm();
    const double top = job.desk.top_z_m;
    GraspSearch s;
    for (size_t i = first; i < job.candidates.size(); ++i) {
      const GraspCandidate& c = job.candidates[i];
      const double z = c.pinch ? top + std::max(kPinchTipLow, job.h - kPinchDepth) : top + job.h + arm.suction_reach_m - kSuctionPress;
      checker.SetGripperGap(c.gap_m);
      checker.SetObstacles(job.with_target);
      checker.SetAllowed({job.request.object, "desk"});
      const Eigen::Vector2d grasp_xy = HoldPoint(job.from, job.from.center_xy_m, c.along_m, 0);
      const PickSolution* pick = &PickSideOf(world, kin, checker, job, c, grasp_xy, z);
      if (!pick->keys) continue;
      if (pick->hit) {
        s.why_not = std::string(c.pinch ? "a pinch" : "the suction cup") + " would hit something at the grasp or above it (" + *pick->hit + ")";
        s.why_status = ExecutionStatus::kNoPlan;
        continue;
      }
      std::optional<KeyPoses> k = pick->keys;
      s.picked = true;
      if (auto place_xy = RoomAtTarget(world, kin, checker, job, c, z, &*k, &s)) {
        const double release = c.pinch ? std::min(c.gap_m, job.narrow + kReleaseOpening) : c.gap_m;
        s.grasp = Grasp{*k, c.pinch, z, c.gap_m, release, grasp_xy, *place_xy};
        s.index = i;
        return s;
      }
    }
    return s;
  }

  // the pick side of candidate `c`, from the cache or solved and stored: IK for the pre-grasp,
  // grasp and lift poses, and what the grasp pose, the pre-grasp pose (the desk included) or the
  // descent between them would hit (an upper arm in the desk, an elbow over a neighbour). The
  // checker holds the grasp's gap, the scene with the target and {target, desk} allowed.
  const PickSolution& PickSideOf(const sim::World& world, const sim::ArmKinematics& kin, CollisionChecker& checker, const Job& job,
                                 const GraspCandidate& c, const Eigen::Vector2d& grasp_xy, double z) const {
    std::string key = PickCache::KeyOf(job, c, grasp_xy, z, world.ArmJointPositions(), world.arm().base_world.translation());
    if (const PickSolution* cached = picks_.Find(key)) return *cached;
    PickSolution solved{SolvePick(kin, world, grasp_xy, z, job.rise, job.closing + c.yaw_offset_rad), std::nullopt};
    if (solved.keys) solved.hit = checker.FirstCollision(solved.keys->grasp);
    if (solved.keys && !solved.hit) {
      checker.SetAllowed({});
      solved.hit = checker.FirstCollision(solved.keys->pregrasp);
      checker.SetAllowed({job.request.object, "desk"});
    }
    std::string blocked;
    if (solved.keys && !solved.hit &&
        !PathClear(checker, StraightPath(kin, solved.keys->pregrasp, solved.keys->grasp, config_.ik), config_.planner.check_step_rad, &blocked)) {
      solved.hit = blocked;
    }
    return picks_.Store(std::move(key), std::move(solved));
  }

  // at the target, holding the object and then letting go, the fingers need room among the
  // others: where they have none, the object may go down up to kTargetNudge off the target (within
  // what counts as placed) if the footprint is free there. The place poses go into `k`; where
  // there is no room, nullopt with the reason in `s`.
  std::optional<Eigen::Vector2d> RoomAtTarget(const sim::World& world, const sim::ArmKinematics& kin, CollisionChecker& checker,
                                              const Job& job, const GraspCandidate& c, double z, KeyPoses* k, GraspSearch* s) const {
    const double release = c.pinch ? std::min(c.gap_m, job.narrow + kReleaseOpening) : c.gap_m;
    const HeldObject held_here = HeldAt(job, HoldPoint(job.from, job.from.center_xy_m, c.along_m, 0), z, k->closing_yaw);
    for (const Eigen::Vector2d& nudge : TargetNudges()) {
      geometry::Footprint at = job.to;
      at.center_xy_m += nudge;
      if (nudge.squaredNorm() > 0 && internal::RefuseTarget(job.desk, at, job.others, config_)) continue;
      const Eigen::Vector2d tool_xy = HoldPoint(job.from, at.center_xy_m, c.along_m, job.turn);
      if (!SolvePlace(kin, world, tool_xy, z, job.rise, job.closing + c.yaw_offset_rad + job.turn, k)) {
        if (s->why_status != ExecutionStatus::kTargetOccupied) s->why_not = "no joint solution for a top-down place at the target";
        if (nudge.isZero()) return std::nullopt;  // out of reach there: a nudge of 1 or 2 cm will not bring it in
        continue;
      }
      checker.SetObstacles(job.scene);
      checker.SetAllowed({"desk"});
      checker.SetHeld(held_here);
      checker.SetGripperGap(c.pinch ? job.narrow : c.gap_m);
      auto hit = checker.FirstCollision(k->place);
      if (!hit) hit = checker.FirstCollision(k->preplace);  // the pre-place pose, holding it
      checker.SetHeld(std::nullopt);
      checker.SetGripperGap(release);
      if (!hit) hit = checker.FirstCollision(k->place);
      checker.SetObstacles(job.with_target);
      checker.SetAllowed({job.request.object, "desk"});
      checker.SetGripperGap(c.gap_m);
      if (!hit) return at.center_xy_m;
      s->why_not = "no room for the gripper at the target (" + *hit + ")";
      s->why_status = ExecutionStatus::kTargetOccupied;
    }
    return std::nullopt;
  }

  // the motions with the grasp chosen: pick, carry, place and home, watching the contact forces
  ExecutionOutcome Execute(Run& r, const std::vector<std::string>& names) {
    sim::World& world = r.world;
    CollisionChecker& checker = r.checker;
    const KeyPoses& keys = r.grasp.keys;
    const bool pinch = r.grasp.pinch;
    ExecutionOutcome& out = r.out;
    Monitor monitor;
    monitor.target = r.job.request.object;
    names_ = names;
    monitor_ = &monitor;
    const geometry::Footprint& to = r.job.to;

    // 1. open, plan to the pre-grasp pose with the target as an obstacle
    world.SetSuction(false);
    world.SetGripperTarget(r.grasp.open_gap, world.arm().gripper_max_force_n);
    checker.SetGripperGap(r.grasp.open_gap);
    checker.SetObstacles(r.job.with_target);
    if (!PlanAndMove(r, keys.pregrasp, "to the pre-grasp pose")) return Finish(r, ExecutionStatus::kNoPlan, out.detail);
    std::optional<std::string> blocked;
    const bool holding = PickUp(r, &blocked);
    if (blocked) {  // back home from the pre-grasp pose: the next placement plans from there
      checker.SetAllowed({});
      PlanAndMove(r, world.arm().home_rad, "home");
      return Finish(r, ExecutionStatus::kNoPlan, "the descent to the grasp is blocked (" + *blocked + ")");
    }
    if (!holding) {
      checker.SetAllowed({});
      PlanAndMove(r, world.arm().home_rad, "home");
      internal::JudgeRest(world, r.job.request.object, to.center_xy_m, to.yaw_rad, config_, &out);
      return Finish(r, ExecutionStatus::kGraspFailed, pinch ? "the fingers closed on nothing" : "the suction cup did not seal");
    }
    // 5. carry: plan to the pre-place pose with the object held
    checker.SetAllowed({});
    checker.SetObstacles(r.job.scene);
    monitor.stage = "carrying it";
    if (!PlanAndMove(r, keys.preplace, "to the pre-place pose")) {
      PutBack(r);
      return Finish(r, ExecutionStatus::kNoPlan, out.detail);
    }
    if (!Holding(world, pinch)) {
      Release(world, pinch, r.grasp.open_gap);
      checker.SetHeld(std::nullopt);
      PlanAndMove(r, world.arm().home_rad, "home");
      internal::JudgeRest(world, r.job.request.object, to.center_xy_m, to.yaw_rad, config_, &out);
      return Finish(r, ExecutionStatus::kDropped, "lost the object while carrying it");
    }
    monitor.stage = "setting it down";
    PutDown(r);
    Hold(world, config_.settle_s);
    out.status = ExecutionStatus::kPlaced;
    internal::JudgeRest(world, r.job.request.object, to.center_xy_m, to.yaw_rad, config_, &out);
    if (out.ok() && monitor.max_force_n > config_.contact_force_limit_n) {
      return Finish(r, ExecutionStatus::kCollision, "pushed " + monitor.max_object + " with " +
                                                         std::to_string(int(std::lround(monitor.max_force_n))) + " N " + monitor.max_stage);
    }
    return Finish(r, out.status, out.detail);
  }

  // 2.-4. down to the grasp, close or seal, lift and check the hold, up to max_attempts times;
  // whether it holds the object (false with `blocked` set where the descent is blocked)
  bool PickUp(Run& r, std::optional<std::string>* blocked) {
    sim::World& world = r.world;
    CollisionChecker& checker = r.checker;
    KeyPoses keys = r.grasp.keys;  // the pick's poses, where a fingertip met the object shifted toward it
    const bool pinch = r.grasp.pinch;
    ExecutionOutcome& out = r.out;
    bool holding = false;
    double open_gap = r.grasp.open_gap;  // widened where the fingers met the object on the way down
    for (out.attempts = 1; out.attempts <= config_.max_attempts && !holding; ++out.attempts) {
      // 2. straight down to the grasp, touching the target (and near the desk) allowed
      checker.SetAllowed({r.job.request.object, "desk"});
      std::string why;
      if (!DescendToGrasp(r, &keys, &open_gap, &why)) {
        *blocked = why;
        return false;
      }
      // 3. close or seal
      if (pinch) {
        world.SetGripperTarget(0, config_.grip_force_n);
        Hold(world, 0.5);
        holding = world.GripperGap() > kMinPinchGap;
        held_gap_ = world.GripperGap();
      } else {
        PressUntilContact(r);
        world.SetSuction(true);
        Hold(world, 0.3);
        holding = world.SuctionSealed();
      }
      // 4. lift and check the hold
      checker.SetHeld(r.held);
      MoveStraight(world, checker, r.kin, keys.grasp, keys.lift, 0.5, /*check=*/false);
      holding = holding && Holding(world, pinch);
      if (!holding) {
        Release(world, pinch, open_gap);
        checker.SetHeld(std::nullopt);
        MoveStraight(world, checker, r.kin, world.ArmJointPositions(), keys.pregrasp, 0.5, false);
      }
    }
    --out.attempts;
    return holding;
  }

  // 2. straight down from the pre-grasp to the grasp pose (false, with why, where the line is
  // blocked); a fingertip that meets the object on the way down (its perceived footprint lay off
  // the object, or narrower than it: a wrist force sensor feels it) rises, the fingers open
  // kPinchWiden wider where the gripper and the neighbours allow, and come down again shifted
  // toward where it met the object, by kPinchShift and then by half as much each time (a fingertip
  // met on the far side next is the object's other edge), kPinchTries descents at most, the last
  // one unguarded. `open_gap` is the fingers' opening, widened here.
  bool DescendToGrasp(Run& r, KeyPoses* k, double* open_gap, std::string* why) {
    std::vector<sim::ArmJoints> down = StraightPath(r.kin, k->pregrasp, k->grasp, config_.ik);
    if (!PathClear(r.checker, down, config_.planner.check_step_rad, why)) return false;
    const std::function<bool()> felt = [this] { return monitor_ && monitor_->felt_target_n > kPinchFeel; };
    double shift = kPinchShift;
    for (int descent = 1;; ++descent, shift /= 2) {
      const bool guarded = r.grasp.pinch && descent < kPinchTries;
      if (Move(r.world, down, 0.35, Trajectory::Timing::kThroughWaypoints, guarded ? felt : nullptr)) return true;
      const Eigen::Vector2d toward = monitor_->felt_target_at_xy - r.kin.ToolPose(r.world.ArmJointPositions()).translation().head<2>();
      MoveStraight(r.world, r.checker, r.kin, r.world.ArmJointPositions(), k->pregrasp, 0.5, false);
      KeyPoses shifted = *k;
      std::vector<sim::ArmJoints> shifted_down;
      std::string blocked;
      const bool shifts = toward.norm() >= 1e-6 && ShiftPoses(r.kin, shift * toward.normalized(), {&shifted.pregrasp, &shifted.grasp, &shifted.lift});
      if (shifts) shifted_down = StraightPath(r.kin, shifted.pregrasp, shifted.grasp, config_.ik);
      // the widest opening whose shifted descent is clear: kPinchWiden wider, else as it was
      std::optional<double> clear_gap;
      if (shifts) {
        const double wider = std::min(r.world.arm().gripper_max_gap_m, *open_gap + kPinchWiden);
        for (double gap : {wider, *open_gap}) {
          r.checker.SetGripperGap(gap);
          if (PathClear(r.checker, shifted_down, config_.planner.check_step_rad, &blocked)) clear_gap = gap;
          if (clear_gap || wider <= *open_gap) break;  // found, or no wider opening to fall back from
        }
        r.checker.SetGripperGap(*open_gap);
      }
      if (!clear_gap) {
        Move(r.world, down, 0.35, Trajectory::Timing::kThroughWaypoints);
        return true;
      }
      if (*clear_gap > *open_gap) {
        *open_gap = *clear_gap;
        r.checker.SetGripperGap(*open_gap);
        r.world.SetGripperTarget(*open_gap, r.world.arm().gripper_max_force_n);
        Hold(r.world, 0.2);
      }
      MoveStraight(r.world, r.checker, r.kin, k->pregrasp, shifted.pregrasp, 0.5, false);
      *k = shifted;
      down = std::move(shifted_down);
    }
  }

  // a guarded descent: where the cup has not met the object at the grasp pose (the perceived top
  // lay above the true one), straight down in small steps until the plunger is pushed in by
  // kSuctionPress, at most kGuardDepth further
  void PressUntilContact(Run& r) {
    sim::World& world = r.world;
    IkOptions step = config_.ik;
    step.restarts = 0;
    for (double extra = kGuardStep; extra <= kGuardDepth + 1e-9 && world.SuctionCompression() < 0.6 * kSuctionPress; extra += kGuardStep) {
      const sim::ArmJoints q = world.ArmJointPositions();
      Eigen::Isometry3d tool = r.kin.ToolPose(q);
      tool.translation().z() -= kGuardStep;
      const IkResult down = SolveIk(r.kin, tool, q, q, step);
      if (!down.ok()) return;
      Move(world, {q, down.q}, 0.2, Trajectory::Timing::kThroughWaypoints);
    }
  }

  // puts the object back where it was taken from, and goes home
  void PutBack(Run& r) {
    const KeyPoses& keys = r.grasp.keys;
    MoveStraight(r.world, r.checker, r.kin, r.world.ArmJointPositions(), keys.grasp, 0.35, false);
    Release(r.world, r.grasp.pinch, r.grasp.open_gap);
    MoveStraight(r.world, r.checker, r.kin, keys.grasp, keys.lift, 0.5, false);
    r.checker.SetHeld(std::nullopt);
    PlanAndMove(r, r.world.arm().home_rad, "home");
  }

  // 6. down, let go, back up and home. The descent is guarded: where the object or the fingers
  // meet another object on the way (the footprints as perceived were off), the arm backs up,
  // shifts the object away from what it met and goes down again; the last descent is unguarded.
  void PutDown(Run& r) {
    KeyPoses k = r.grasp.keys;
    Eigen::Vector2d place_xy = r.grasp.place_xy;
    r.checker.SetAllowed({"desk"});
    for (int descent = 1;; ++descent) {
      const bool last = descent == kSetDownTries;
      const auto felt = [this] { return monitor_ && monitor_->felt_n > kSetDownFeel; };
      if (MoveStraightUntil(r.world, r.kin, k.preplace, k.place, 0.35, last ? std::function<bool()>() : felt)) break;
      // away from where it met the other object, through the tool's axis
      const Eigen::Vector2d away = r.kin.ToolPose(r.world.ArmJointPositions()).translation().head<2>() - monitor_->felt_at_xy;
      const Eigen::Vector2d shift = away.norm() > 1e-6 ? Eigen::Vector2d(kSetDownShift * away.normalized()) : Eigen::Vector2d::Zero();
      MoveStraight(r.world, r.checker, r.kin, r.world.ArmJointPositions(), k.preplace, 0.5, false);
      KeyPoses shifted = k;
      if (shift.isZero() || (place_xy + shift - r.job.to.center_xy_m).norm() > kSetDownOffset || !ShiftPoses(r.kin, shift, {&shifted.preplace, &shifted.place})) {
        MoveStraight(r.world, r.checker, r.kin, k.preplace, k.place, 0.35, false);
        break;
      }
      MoveStraight(r.world, r.checker, r.kin, k.preplace, shifted.preplace, 0.5, false);
      k = shifted;
      place_xy += shift;
    }
    if (monitor_) monitor_->stage = "letting go";
    // the fingers open past the object as they hold it (perception may have seen it narrower)
    const double release = r.grasp.pinch ? std::max(r.grasp.release_gap, std::min(r.world.arm().gripper_max_gap_m, held_gap_ + kReleaseOpening))
                                         : r.grasp.release_gap;
    Release(r.world, r.grasp.pinch, release);
    r.checker.SetHeld(std::nullopt);
    if (monitor_) monitor_->stage = "rising from it";
    MoveStraight(r.world, r.checker, r.kin, k.place, k.preplace, 0.5, false);
    if (monitor_) monitor_->stage = "going home";
    SeenObject placed = r.job.seen;
    placed.footprint = r.job.to;
    placed.footprint.center_xy_m = place_xy;
    std::vector<SeenObject> after = r.job.scene;
    after.push_back(placed);
    r.checker.SetObstacles(after);
    r.checker.SetAllowed({});
    PlanAndMove(r, r.world.arm().home_rad, "home");
  }

  // the outcome with `status` and `detail` and the largest contact force seen; stops watching
  ExecutionOutcome Finish(Run& r, ExecutionStatus status, std::string detail) {
    r.out.status = status;
    r.out.detail = std::move(detail);
    r.out.max_contact_force_n = monitor_->max_force_n;
    r.out.contact_object = monitor_->max_object;
    monitor_ = nullptr;
    return r.out;
  }

  // plans a collision-free path to `goal` and follows it; false (with why in the outcome's detail)
  // where there is none
  bool PlanAndMove(Run& r, const sim::ArmJoints& goal, const char* what) {
    ExecutionOutcome& out = r.out;
    const PlanResult plan = PlanJointPath(r.checker, r.world.ArmJointPositions(), goal, config_.planner, config_.seed + uint64_t(out.plans));
    ++out.plans;
    out.plan_time_s += plan.plan_time_s;
    if (!plan.ok()) {
      out.detail = std::string("no collision-free path ") + what + " (" + std::string(PlanStatusName(plan.status));
      const sim::ArmJoints& end = plan.status == PlanStatus::kInvalidStart ? r.world.ArmJointPositions() : goal;
      const bool invalid_end = plan.status == PlanStatus::kInvalidStart || plan.status == PlanStatus::kInvalidGoal;
      if (const auto hit = r.checker.FirstCollision(end); invalid_end && hit) out.detail += ": " + *hit;
      out.detail += ")";
      return false;
    }
    Move(r.world, plan.path, 1.0);
    return true;
  }

  // IK for the pick's key poses (pre-grasp, grasp, lift) with the fingers closing along
  // `grasp_yaw`; std::nullopt if one has no solution
  std::optional<KeyPoses> SolvePick(const sim::ArmKinematics& kin, const sim::World& world, const Eigen::Vector2d& from,
                                    double grasp_z, double rise, double grasp_yaw) const {
    KeyPoses k;
    k.closing_yaw = grasp_yaw;
    return SolveAt(kin, world, from, grasp_z + rise, grasp_yaw, world.ArmJointPositions(), &k.pregrasp) &&
                   SolveAt(kin, world, from, grasp_z, grasp_yaw, k.pregrasp, &k.grasp) &&
                   SolveAt(kin, world, from, grasp_z + rise, grasp_yaw, k.grasp, &k.lift)
               ? std::optional<KeyPoses>(k)
               : std::nullopt;
  }

  // IK for the place's key poses (pre-place, place) at `to` with the fingers along `place_yaw`,
  // into `k`; false if one has no solution
  bool SolvePlace(const sim::ArmKinematics& kin, const sim::World& world, const Eigen::Vector2d& to, double grasp_z, double rise,
                  double place_yaw, KeyPoses* k) const {
    return SolveAt(kin, world, to, grasp_z + kRelease + rise, place_yaw, k->lift, &k->preplace) &&
           SolveAt(kin, world, to, grasp_z + kRelease, place_yaw, k->preplace, &k->place);
  }

  bool SolveAt(const sim::ArmKinematics& kin, const sim::World& world, const Eigen::Vector2d& xy, double z, double yaw,
               const sim::ArmJoints& seed, sim::ArmJoints* q) const {
    const IkResult r = SolveIk(kin, TopDownTool({xy.x(), xy.y(), z}, yaw), seed, ReadyPosture(world, xy), config_.ik);
    if (r.ok()) *q = r.q;
    return r.ok();
  }

  // follows `path` at `speed` (a fraction of the limits); false where `stop` ended it early
  bool Move(sim::World& world, const std::vector<sim::ArmJoints>& path, double speed,
            Trajectory::Timing timing = Trajectory::Timing::kStopAtWaypoints, const std::function<bool()>& stop = nullptr) {
    MotionLimits limits = config_.limits;
    limits.max_velocity *= speed;
    limits.max_acceleration *= speed;
    return internal::FollowPath(world, path, limits, [&] { StepWatched(world); }, timing, stop);
  }

  // the poses `qs` shifted by `shift_xy_m` in the desk plane; false without IK for one of them
  bool ShiftPoses(const sim::ArmKinematics& kin, const Eigen::Vector2d& shift_xy_m, std::initializer_list<sim::ArmJoints*> qs) const {
    for (sim::ArmJoints* q : qs) {
      Eigen::Isometry3d tool = kin.ToolPose(*q);
      tool.translation().head<2>() += shift_xy_m;
      const IkResult moved = SolveIk(kin, tool, *q, *q, config_.ik);
      if (!moved.ok()) return false;
      *q = moved.q;
    }
    return true;
  }

  // a straight tool-space line from a to b (IK every centimetre, seeded along the way); false if
  // (when checking) a segment collides, with what in `blocked`
  bool MoveStraight(sim::World& world, const CollisionChecker& checker, const sim::ArmKinematics& kin, const sim::ArmJoints& a,
                    const sim::ArmJoints& b, double speed, bool check = true, std::string* blocked = nullptr) {
    const std::vector<sim::ArmJoints> path = StraightPath(kin, a, b, config_.ik);
    std::string why;
    if (check && !PathClear(checker, path, config_.planner.check_step_rad, &why)) {
      if (blocked) *blocked = why;
      return false;
    }
    Move(world, path, speed, Trajectory::Timing::kThroughWaypoints);
    return true;
  }

  // the straight line from a to b, unchecked; false where `stop` ended it early
  bool MoveStraightUntil(sim::World& world, const sim::ArmKinematics& kin, const sim::ArmJoints& a, const sim::ArmJoints& b, double speed,
                         const std::function<bool()>& stop) {
    return Move(world, StraightPath(kin, a, b, config_.ik), speed, Trajectory::Timing::kThroughWaypoints, stop);
  }

  void Release(sim::World& world, bool pinch, double open_gap) {
    if (pinch) world.SetGripperTarget(open_gap, world.arm().gripper_max_force_n);
    world.SetSuction(false);
    Hold(world, 0.3);
  }

  static bool Holding(const sim::World& world, bool pinch) {
    return pinch ? world.GripperGap() > kMinPinchGap : world.SuctionSealed();
  }

  void Hold(sim::World& world, double seconds) {
    const int n = std::max(1, int(std::lround(seconds / world.timestep_s())));
    for (int i = 0; i < n; ++i) StepWatched(world);
  }

  void StepWatched(sim::World& world) {
    StepObserved(world, 1);
    if (monitor_) monitor_->Watch(world, names_);
  }

  ExecutorConfig config_;
  std::optional<sim::ArmKinematics> kin_;  // for the world numbered kin_serial_
  uint64_t kin_serial_ = 0;
  mutable PickCache picks_;  // the pick side of the grasps solved so far
  Monitor* monitor_ = nullptr;
  std::vector<std::string> names_;
  double held_gap_ = 0;  // the fingers' gap as they closed on the object (a pinch)
};

}  // namespace

std::unique_ptr<Executor> MakeArmExecutor(const ExecutorConfig& config) { return std::make_unique<ArmExecutor>(config); }

}  // namespace hitf::planning
