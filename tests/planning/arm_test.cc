// The arm: IK, time parameterization, FCL collision checking, OMPL planning (deterministic per
// seed), the Umeyama fit and the camera calibration, and pick-and-place through dynamics.
#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <nlohmann/json.hpp>

#include "common/common.h"
#include "planning/planning.h"
#include "tests/sim/sim_fixture.h"

namespace hitf::planning {
namespace {

using sim::testing::Library;
const sim::SceneManifest& Manifest() { return sim::testing::DefaultManifest(); }

// a desk with `objects` (none: an empty desk, one object parked off it)
sim::World WorldWith(std::vector<sim::ObjectPlacement> objects, uint64_t seed = 1) {
  if (objects.empty()) objects = {{Library().objects().front().name, std::nullopt, std::nullopt, true}};
  sim::WorldOptions o;
  o.seed = seed;
  o.user_present = false;
  o.objects = std::move(objects);
  sim::World world = sim::World::Build(Manifest(), Library(), o);
  world.Step(100);
  return world;
}

TEST(Arm, WorldArmApiMovesTheJointsAndTheGripperWithinLimits) {
  sim::World world = WorldWith({});
  const sim::ArmDescription& arm = world.arm();
  EXPECT_LT((world.ArmJointPositions() - arm.home_rad).cwiseAbs().maxCoeff(), 0.02) << "the arm starts at home";
  for (int k = 0; k < 6; ++k) EXPECT_LT(arm.lower_rad[k], arm.upper_rad[k]);
  sim::ArmJoints goal = arm.home_rad;
  goal[0] += 0.3, goal[2] -= 0.2;
  world.SetArmTargets(goal);
  world.Step(int(2.0 / world.timestep_s()));
  EXPECT_LT((world.ArmJointPositions() - goal).cwiseAbs().maxCoeff(), 0.01) << "position servos reach their targets";
  // forward kinematics on a private copy agrees with the world's own site
  sim::ArmKinematics kin(world);
  const Eigen::Vector3d tcp = kin.ToolPose(world.ArmJointPositions()).translation();
  const int site = mj_name2id(world.model(), mjOBJ_SITE, "arm/tcp");
  ASSERT_GE(site, 0);
  EXPECT_LT((tcp - Eigen::Vector3d(world.data()->site_xpos + 3 * site)).norm(), 1e-3);
  // the gripper opens and closes; the force limit is applied
  world.SetGripperTarget(0.06, arm.gripper_max_force_n);
  world.Step(int(1.0 / world.timestep_s()));
  EXPECT_NEAR(world.GripperGap(), 0.06, 0.003);
  world.SetGripperTarget(0.0, 5.0);
  world.Step(int(1.0 / world.timestep_s()));
  EXPECT_LT(world.GripperGap(), 0.003);
}

TEST(Arm, IkReachesTopDownAboveEveryRegionAndSaysWhenItCannot) {
  sim::World world = WorldWith({});
  sim::ArmKinematics kin(world);
  for (const auto& [letter, c] : Manifest().desk.LetterToCoord()) {
    SCOPED_TRACE(letter);
    const Eigen::Vector3d target = c + Eigen::Vector3d(0, 0, 0.10);
    const IkResult r = SolveIk(kin, TopDownTool(target, 0.4), ReadyPosture(world, target.head<2>()), ReadyPosture(world, target.head<2>()));
    ASSERT_TRUE(r.ok());
    const Eigen::Isometry3d pose = kin.ToolPose(r.q);
    EXPECT_LT((pose.translation() - target).norm(), 1e-3);
    EXPECT_LT((pose.linear().col(2) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-2) << "the gripper points down";
    for (int k = 0; k < 6; ++k) {
      EXPECT_GE(r.q[k], world.arm().lower_rad[k] - 1e-9);
      EXPECT_LE(r.q[k], world.arm().upper_rad[k] + 1e-9);
    }
  }
  const Eigen::Vector3d far(0, 2.5, 0.8);  // 3 m from the base
  EXPECT_EQ(SolveIk(kin, TopDownTool(far, 0), ReadyPosture(world, far.head<2>()), ReadyPosture(world, far.head<2>())).status, IkStatus::kNoIk);
}

// samples `t` every millisecond: within the limits (the acceleration by finite differences),
// from rest at the path's start to rest at its end
// (with `corners`, velocity only: a piecewise-linear path turns its joint velocities at waypoints)
void ExpectWithinLimits(const Trajectory& t, const std::vector<sim::ArmJoints>& path, const MotionLimits& limits, bool corners = false) {
  ASSERT_GT(t.duration_s(), 0);
  const double dt = 1e-3;
  sim::ArmJoints q, qd, q_prev, qd_prev;
  t.Sample(0, &q_prev, &qd_prev);
  EXPECT_LT((q_prev - path.front()).norm(), 1e-9);
  EXPECT_LT(qd_prev.norm(), 1e-9) << "starts at rest";
  double worst_v = 0, worst_a = 0;  // as fractions of the limits
  for (double s = dt; s <= t.duration_s(); s += dt) {
    t.Sample(s, &q, &qd);
    for (int k = 0; k < 6; ++k) {
      worst_v = std::max(worst_v, std::abs(qd[k]) / limits.max_velocity[k]);
      worst_a = std::max(worst_a, std::abs(qd[k] - qd_prev[k]) / dt / limits.max_acceleration[k]);
    }
    q_prev = q, qd_prev = qd;
  }
  EXPECT_LE(worst_v, 1.001);
  if (!corners) {
    EXPECT_LE(worst_a, 1.05);
  }
  EXPECT_GT(worst_v, 0.3) << "and not needlessly slow";
  t.Sample(t.duration_s(), &q, &qd);
  EXPECT_LT((q - path.back()).norm(), 1e-9);
  EXPECT_LT(qd.norm(), 1e-9) << "ends at rest";
}

TEST(Arm, TrajectoryStaysWithinVelocityAndAccelerationLimits) {
  const MotionLimits limits;
  sim::ArmJoints a = sim::ArmJoints::Zero(), b = a, c = a;
  b << 1.0, -0.5, 0.3, 0.0, 0.8, -1.2;
  c << 1.5, 0.2, -0.4, 0.3, 0.0, 0.5;
  {
    SCOPED_TRACE("a planner's path with corners, stopping at each");
    const std::vector<sim::ArmJoints> path = {a, b, c};
    ExpectWithinLimits(Trajectory::FromPath(path, limits, Trajectory::Timing::kStopAtWaypoints), path, limits);
  }
  {
    SCOPED_TRACE("a densely sampled line, through its waypoints");
    std::vector<sim::ArmJoints> line;
    for (int i = 0; i <= 30; ++i) line.push_back(a + (b - a) * (i / 30.0));
    ExpectWithinLimits(Trajectory::FromPath(line, limits, Trajectory::Timing::kThroughWaypoints), line, limits);
  }
  {
    SCOPED_TRACE("a densely sampled smooth arc, through its waypoints");
    std::vector<sim::ArmJoints> arc;
    for (int i = 0; i <= 40; ++i) {
      const double s = i / 40.0;
      sim::ArmJoints q;
      q << std::sin(s), 0.5 * (1 - std::cos(s)), 0.3 * s, -0.2 * s, 0.4 * s * s, 0.0;
      arc.push_back(q);
    }
    ExpectWithinLimits(Trajectory::FromPath(arc, limits, Trajectory::Timing::kThroughWaypoints), arc, limits, /*corners=*/true);
  }
  EXPECT_THROW(Trajectory::FromPath({}, limits), std::invalid_argument);
  MotionLimits bad;
  bad.max_velocity[2] = 0;
  EXPECT_THROW(Trajectory::FromPath({a, b}, bad), std::invalid_argument);
}

TEST(Arm, CollisionCheckerSeesObstaclesTheDeskAndWhatIsAllowed) {
  sim::World world = WorldWith({});
  sim::ArmKinematics kin(world);
  CollisionChecker checker(kin, Manifest().desk);
  EXPECT_TRUE(checker.Valid(world.arm().home_rad));
  const double top = Manifest().desk.top_z_m;
  const Eigen::Vector3d spot(0.1, 0.0, top + 0.03);
  const IkResult low = SolveIk(kin, TopDownTool(spot, 0), ReadyPosture(world, spot.head<2>()), ReadyPosture(world, spot.head<2>()));
  ASSERT_TRUE(low.ok());
  EXPECT_TRUE(checker.Valid(low.q)) << checker.FirstCollision(low.q).value_or("");
  // a 10 cm box standing where the fingers are
  SeenObject box{"box", {{0.1, 0.0}, {0.03, 0.03}, 0.0}, 0.10};
  checker.SetObstacles({box});
  const auto hit = checker.FirstCollision(low.q);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NE(hit->find("box"), std::string::npos) << *hit;
  checker.SetAllowed({"box"});
  EXPECT_TRUE(checker.Valid(low.q));
  checker.SetAllowed({});
  // the tool below the desk top
  const Eigen::Vector3d under(0.1, 0.0, top - 0.02);
  const IkResult sunk = SolveIk(kin, TopDownTool(under, 0), low.q, ReadyPosture(world, under.head<2>()));
  ASSERT_TRUE(sunk.ok());
  checker.SetObstacles({});
  EXPECT_FALSE(checker.Valid(sunk.q));
  // joint limits
  sim::ArmJoints beyond = world.arm().home_rad;
  beyond[1] = world.arm().upper_rad[1] + 0.1;
  EXPECT_FALSE(checker.Valid(beyond));
}

TEST(Arm, PlannerGoesAroundObstaclesAndRepeatsWithTheSameSeed) {
  sim::World world = WorldWith({});
  sim::ArmKinematics kin(world);
  CollisionChecker checker(kin, Manifest().desk);
  const double top = Manifest().desk.top_z_m;
  const Eigen::Vector3d a(-0.25, 0.0, top + 0.05), b(0.25, 0.0, top + 0.05);
  const IkResult qa = SolveIk(kin, TopDownTool(a, 0), ReadyPosture(world, a.head<2>()), ReadyPosture(world, a.head<2>()));
  const IkResult qb = SolveIk(kin, TopDownTool(b, 0), ReadyPosture(world, b.head<2>()), ReadyPosture(world, b.head<2>()));
  ASSERT_TRUE(qa.ok() && qb.ok());
  // a wall between the two spots: the straight joint-space move is blocked
  checker.SetObstacles({{"wall", {{0.0, -0.1}, {0.02, 0.25}, 0.0}, 0.30}});
  ASSERT_TRUE(checker.Valid(qa.q) && checker.Valid(qb.q));
  ASSERT_FALSE(checker.SegmentValid(qa.q, qb.q));
  PlannerConfig config;
  const PlanResult p1 = PlanJointPath(checker, qa.q, qb.q, config, 42);
  ASSERT_TRUE(p1.ok()) << PlanStatusName(p1.status);
  EXPECT_FALSE(p1.direct);
  EXPECT_LT((p1.path.front() - qa.q).norm(), 1e-9);
  EXPECT_LT((p1.path.back() - qb.q).norm(), 1e-9);
  for (size_t i = 1; i < p1.path.size(); ++i) EXPECT_TRUE(checker.SegmentValid(p1.path[i - 1], p1.path[i], config.check_step_rad));
  const PlanResult p2 = PlanJointPath(checker, qa.q, qb.q, config, 42);
  ASSERT_EQ(p1.path.size(), p2.path.size());
  for (size_t i = 0; i < p1.path.size(); ++i) EXPECT_EQ(p1.path[i], p2.path[i]) << "same seed, same path";
  // an invalid goal is said so
  sim::ArmJoints beyond = qb.q;
  beyond[1] = world.arm().upper_rad[1] + 0.1;
  EXPECT_EQ(PlanJointPath(checker, qa.q, beyond, config, 1).status, PlanStatus::kInvalidGoal);
  // bad config
  EXPECT_THROW(PlannerConfig::FromJson(nlohmann::json{{"planner", "Teleport"}}, "planner.json"), InputError);
  EXPECT_THROW(PlannerConfig::FromJson(nlohmann::json{{"time_limit", 1}}, "planner.json"), InputError);
}

TEST(Arm, RigidFitRecoversATransformAndRefusesTooFewPoints) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  truth.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  truth.translation() = Eigen::Vector3d(0.3, -0.2, 1.1);
  std::vector<Eigen::Vector3d> from, to;
  for (int i = 0; i < 8; ++i) {
    from.emplace_back(u(rng), u(rng), u(rng));
    to.push_back(truth * from.back());
  }
  const Eigen::Isometry3d fit = FitRigidTransform(from, to);
  EXPECT_LT((fit.matrix() - truth.matrix()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_THROW(FitRigidTransform({from[0], from[1]}, {to[0], to[1]}), std::invalid_argument);
  EXPECT_THROW(FitRigidTransform(from, {to[0], to[1], to[2]}), std::invalid_argument);
}

TEST(Arm, CalibrationFitsTheDeskCameraWithinMillimetres) {
  sim::World world = WorldWith({});
  const auto renderer = sim::Renderer::Create(world, sim::GlBackendFromEnvironment());
  if (renderer->backend() == sim::GlBackend::kNone) GTEST_SKIP() << "no GL: " << renderer->description();
  CalibrationOptions o;
  o.poses = 8;
  o.noise_m = 0.001;
  o.seed = 5;
  const CalibrationResult r = Calibrate(world, *renderer, o);
  EXPECT_EQ(r.poses_used, 8);
  EXPECT_LT(r.translation_error_m, 0.003);
  EXPECT_LT(r.rotation_error_deg, 0.3);
  EXPECT_LT(r.rms_residual_m, 0.004);
  EXPECT_LT((world.ArmJointPositions() - world.arm().home_rad).cwiseAbs().maxCoeff(), 0.02) << "back home";
}

class ArmExecutorTest : public testing::Test {
 protected:
  static sim::World Desk() {
    return WorldWith({{"cup_white_ceramic", Eigen::Vector2d(-0.15, 0.0), 0.0},
                      {"book_red_paper", Eigen::Vector2d(0.15, -0.05), 0.3},
                      {"bottle_blue_plastic", Eigen::Vector2d(0.0, 0.12), 0.0}});
  }
  static PlaceRequest Request(const sim::World& world, const std::string& object, const Eigen::Vector2d& target, double yaw) {
    PlaceRequest r;
    r.object = object;
    r.target_xy_m = target;
    r.yaw_rad = yaw;
    r.seen = SeenFromTruth(world, object);
    r.obstacles = SeenOthersFromTruth(world, object);
    return r;
  }
};

TEST_F(ArmExecutorTest, PicksAndPlacesACupByPinchAndABookBySuction) {
  sim::World world = Desk();
  auto executor = MakeExecutor("arm");
  const auto cup = executor->Place(world, Request(world, "cup_white_ceramic", {-0.3, -0.1}, 0.5));
  ASSERT_TRUE(cup.ok()) << ExecutionStatusName(cup.status) << ": " << cup.detail;
  EXPECT_EQ(cup.grasp, "pinch");
  EXPECT_LT(cup.position_error_m, 0.01);
  EXPECT_TRUE(cup.final_state.upright);
  EXPECT_GT(cup.sim_time_s, 1.0) << "it moved through dynamics";
  EXPECT_GE(cup.plans, 1);
  const auto book = executor->Place(world, Request(world, "book_red_paper", {0.3, 0.05}, 0.0));
  ASSERT_TRUE(book.ok()) << ExecutionStatusName(book.status) << ": " << book.detail;
  EXPECT_EQ(book.grasp, "suction");
  EXPECT_LT(book.position_error_m, 0.01);
  EXPECT_LT(book.max_contact_force_n, 5.0) << book.contact_object;
  EXPECT_LT((world.ArmJointPositions() - world.arm().home_rad).cwiseAbs().maxCoeff(), 0.02) << "back home";
}

TEST_F(ArmExecutorTest, RefusalsLeaveTheObjectWhereItWas) {
  sim::World world = Desk();
  auto executor = MakeExecutor("arm");
  const Eigen::Vector3d before = world.ObjectStateOf("cup_white_ceramic").position_world_m;
  PlaceRequest unseen = Request(world, "cup_white_ceramic", {-0.3, -0.1}, 0);
  unseen.seen.reset();
  EXPECT_EQ(executor->Place(world, unseen).status, ExecutionStatus::kNotSeen);
  // onto the bottle it believes is there
  EXPECT_EQ(executor->Place(world, Request(world, "cup_white_ceramic", {0.0, 0.12}, 0)).status, ExecutionStatus::kTargetOccupied);
  EXPECT_EQ(executor->Place(world, Request(world, "cup_white_ceramic", {0.9, 0.0}, 0)).status, ExecutionStatus::kOffDesk);
  PlaceRequest teapot = Request(world, "cup_white_ceramic", {-0.3, -0.1}, 0);
  teapot.object = "teapot";
  EXPECT_EQ(executor->Place(world, teapot).status, ExecutionStatus::kUnknownObject);
  EXPECT_LT((world.ObjectStateOf("cup_white_ceramic").position_world_m - before).norm(), 2e-3);
  EXPECT_THROW(MakeExecutor("arm", [] { ExecutorConfig c; c.grasp = "magnet"; return c; }()), InputError);
  EXPECT_THROW(MakeExecutor("teleport"), InputError);
}

TEST_F(ArmExecutorTest, TakesAPencilByItsEndWhereATallBottleStandsBesideItsMiddle) {
  // the wrist above the pencil's middle would hit the bottle; the cup takes it near one end
  sim::World world = WorldWith({{"pencil_yellow_wood", Eigen::Vector2d(0.1, 0.0), 0.0}, {"bottle_silver_metal", Eigen::Vector2d(0.07, 0.06), 0.0}});
  auto executor = MakeExecutor("arm");
  const PlaceRequest request = Request(world, "pencil_yellow_wood", {-0.25, -0.15}, M_PI / 2);
  EXPECT_FALSE(executor->Check(world, request).has_value());
  const auto out = executor->Place(world, request);
  ASSERT_TRUE(out.ok()) << ExecutionStatusName(out.status) << ": " << out.detail;
  EXPECT_EQ(out.grasp, "suction");
  EXPECT_LT(out.position_error_m, 0.02);
  EXPECT_LT(out.max_contact_force_n, 5.0) << out.contact_object;
  EXPECT_TRUE(world.ObjectStateOf("bottle_silver_metal").upright);
}

TEST_F(ArmExecutorTest, ASetDownThatMeetsANeighbourPerceivedTooSmallShiftsAwayFromIt) {
  // the book is seen 2 cm narrower on each side than it is: the target beside it checks out, and
  // the lipstick's true footprint reaches 6 mm into the book's
  sim::World world = WorldWith({{"lipstick_red_metal", Eigen::Vector2d(-0.2, 0.1), 0.0}, {"book_red_paper", Eigen::Vector2d(0.15, -0.05), 0.0}});
  auto executor = MakeExecutor("arm");
  PlaceRequest request = Request(world, "lipstick_red_metal", {0.0675, -0.05}, M_PI / 2);  // the fingers close along y there
  for (auto& o : request.obstacles) o.footprint.half_extents_m.x() -= 0.02;
  EXPECT_FALSE(executor->Check(world, request).has_value());
  const auto out = executor->Place(world, request);
  ASSERT_TRUE(out.ok()) << ExecutionStatusName(out.status) << ": " << out.detail;
  EXPECT_LT(out.max_contact_force_n, 5.0) << out.contact_object;
  EXPECT_LT(out.position_error_m, 0.03);
  EXPECT_GT(out.position_error_m, 0.004) << "set down away from the book, not at the target";
  EXPECT_TRUE(out.final_state.upright);
}

TEST_F(ArmExecutorTest, AFingertipThatMeetsAMugSeenOffItsBodyMovesTheGraspTowardIt) {
  // the mug is seen 2.5 cm off along the fingers' closing direction (y): a fingertip comes down on
  // its rim; the fingers rise, shift toward it and take the mug upright
  sim::World world = WorldWith({{"mug_yellow_ceramic", Eigen::Vector2d(-0.15, 0.0), 0.0}});
  auto executor = MakeExecutor("arm");
  PlaceRequest request = Request(world, "mug_yellow_ceramic", {0.2, 0.1}, 0.0);
  request.seen->footprint.center_xy_m.y() += 0.025;
  const auto out = executor->Place(world, request);
  ASSERT_TRUE(out.ok()) << ExecutionStatusName(out.status) << ": " << out.detail;
  EXPECT_EQ(out.grasp, "pinch");
  EXPECT_TRUE(out.final_state.upright);
  EXPECT_LT(out.position_error_m, 0.02) << "set down where the shifted grasp took it";
}

TEST_F(ArmExecutorTest, APlantPotSeenNarrowerThanItIsIsTakenAndLetGo) {
  // the pot is seen 1.1 cm narrower on each side (its rim's edge lost to the depth camera) and 1 cm
  // off: the open fingers land on its rim from both sides in turn, so they open wider and close in
  // on it by halves; at the target they open past the pot as they hold it (not past the width
  // perception saw, which would leave it wedged between them and carried off the desk)
  sim::World world = WorldWith({{"plant_pot_white_ceramic", Eigen::Vector2d(-0.15, 0.0), 0.0}});
  auto executor = MakeExecutor("arm");
  PlaceRequest request = Request(world, "plant_pot_white_ceramic", {0.2, 0.1}, 0.0);
  request.seen->footprint.half_extents_m -= Eigen::Vector2d(0.011, 0.011);
  request.seen->footprint.center_xy_m += Eigen::Vector2d(0.007, 0.007);
  const auto out = executor->Place(world, request);
  ASSERT_TRUE(out.ok()) << ExecutionStatusName(out.status) << ": " << out.detail;
  EXPECT_EQ(out.grasp, "pinch");
  EXPECT_TRUE(out.final_state.upright);
  EXPECT_TRUE(out.final_state.on_desk);
  EXPECT_LT(out.position_error_m, 0.03);
}

TEST_F(ArmExecutorTest, TheDryRunsCachesChangeNoOutcome) {
  // checks of other spots first (their pick solutions cached) leave the placement as it would be
  std::vector<Eigen::Vector3d> rests;
  for (bool checked : {false, true}) {
    sim::World world = Desk();
    auto executor = MakeExecutor("arm");
    if (checked) {
      for (const Eigen::Vector2d& spot : {Eigen::Vector2d(-0.3, 0.2), Eigen::Vector2d(0.3, -0.2), Eigen::Vector2d(0.25, 0.2)}) {
        executor->Check(world, Request(world, "cup_white_ceramic", spot, 1.0));
      }
    }
    const auto out = executor->Place(world, Request(world, "cup_white_ceramic", {0.25, 0.2}, 1.0));
    ASSERT_TRUE(out.ok()) << out.detail;
    rests.push_back(out.final_state.position_world_m);
  }
  EXPECT_EQ(rests[0], rests[1]);
}

TEST_F(ArmExecutorTest, SameSeedSameOutcome) {
  ExecutorConfig config;
  config.seed = 9;
  std::vector<Eigen::Vector3d> rests;
  for (int run = 0; run < 2; ++run) {
    sim::World world = Desk();
    const auto out = MakeExecutor("arm", config)->Place(world, Request(world, "cup_white_ceramic", {0.25, 0.2}, 1.0));
    ASSERT_TRUE(out.ok()) << out.detail;
    rests.push_back(out.final_state.position_world_m);
  }
  EXPECT_EQ(rests[0], rests[1]);
}

}  // namespace
}  // namespace hitf::planning
