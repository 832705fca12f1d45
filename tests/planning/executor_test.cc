// The kinematic executor: honest refusals (occupied, off the desk, outside the workspace, unknown
// object) and a placement that lands where it was asked, turned to the requested footprint.
#include <cmath>

#include <gtest/gtest.h>

#include "planning/planning.h"

namespace hitf::planning {
namespace {

class ExecutorTest : public testing::Test {
 protected:
  void SetUp() override {
    sim::WorldOptions o;
    o.seed = 1;
    o.objects = {{"book_red_paper", Eigen::Vector2d(-0.2, 0.0), 0.0}, {"ruler_brown_wood", Eigen::Vector2d(0.2, 0.1), 0.0}};
    world_.emplace(sim::World::Build(manifest_, library_, o));
    world_->Step(100);
    executor_ = MakeExecutor("kinematic");
  }
  sim::SceneManifest manifest_ = sim::SceneManifest::Resolve("desk_default");
  sim::ObjectLibrary library_ = sim::ObjectLibrary::LoadDefault();
  std::optional<sim::World> world_;
  std::unique_ptr<Executor> executor_;
};

TEST_F(ExecutorTest, RefusesTargetsItCannotReachOrThatAreTaken) {
  const auto before = world_->ObjectStateOf("ruler_brown_wood").position_world_m;
  auto out = executor_->Place(*world_, {"ruler_brown_wood", {-0.2, 0.0}, 0});
  EXPECT_EQ(out.status, ExecutionStatus::kTargetOccupied);
  EXPECT_NE(out.detail.find("book_red_paper"), std::string::npos) << out.detail;
  out = executor_->Place(*world_, {"ruler_brown_wood", {0.9, 0.0}, 0});
  EXPECT_EQ(out.status, ExecutionStatus::kOffDesk);
  const double edge_x = manifest_.desk.center_xy_m.x() + manifest_.desk.size_xy_m.x() / 2;
  out = executor_->Place(*world_, {"ruler_brown_wood", {edge_x - 0.05, -0.2}, 0});  // a 30 cm ruler 5 cm from the edge
  EXPECT_EQ(out.status, ExecutionStatus::kOutsideWorkspace);
  EXPECT_EQ(executor_->Place(*world_, {"teapot", {0, 0}, 0}).status, ExecutionStatus::kUnknownObject);
  // nothing moved
  EXPECT_LT((world_->ObjectStateOf("ruler_brown_wood").position_world_m - before).norm(), 1e-3);
}

TEST_F(ExecutorTest, PlacesOnAFreeSpotTurnedToTheRequestedFootprint) {
  const Eigen::Vector2d target(0.3, -0.05);
  // a footprint long along y: the ruler (long along its own x) must be turned a quarter
  const auto out = executor_->Place(*world_, {"ruler_brown_wood", target, 0.0, Eigen::Vector2d(0.01, 0.15)});
  ASSERT_TRUE(out.ok()) << ExecutionStatusName(out.status) << ": " << out.detail;
  EXPECT_TRUE(out.final_state.on_desk);
  EXPECT_TRUE(out.final_state.upright);
  const auto& info = library_.Get("ruler_brown_wood");
  const sim::Footprint f = info.FootprintAt(out.final_state.position_world_m.head<2>(), out.final_state.yaw_rad);
  EXPECT_LT((f.center_xy_m - target).norm(), 0.01);
  EXPECT_NEAR(std::abs(std::sin(out.final_state.yaw_rad)), 1.0, 0.05);
  EXPECT_EQ(out.final_state.region, manifest_.desk.RegionAt(target.x(), target.y()));
  EXPECT_GT(out.sim_time_s, 0);
}

TEST_F(ExecutorTest, ChecksAPlacementWithoutMovingAnything) {
  const SeenObject ruler = SeenFromTruth(*world_, "ruler_brown_wood");
  const std::vector<SeenObject> others = SeenOthersFromTruth(*world_, "ruler_brown_wood");
  const double t0 = world_->time_s();
  const auto q0 = world_->ArmJointPositions();
  for (const char* name : {"kinematic", "arm"}) {
    auto executor = MakeExecutor(name);
    SCOPED_TRACE(name);
    // a free spot in reach: feasible
    PlaceRequest free{"ruler_brown_wood", {0.15, -0.12}, 0.0, ruler.footprint.half_extents_m, ruler, others};
    const auto ok = executor->Check(*world_, free);
    EXPECT_FALSE(ok) << (ok ? ok->detail : "");
    // on the book: taken, as Place would say
    PlaceRequest taken = free;
    taken.target_xy_m = {-0.2, 0.0};
    const auto no = executor->Check(*world_, taken);
    ASSERT_TRUE(no);
    EXPECT_EQ(no->status, ExecutionStatus::kTargetOccupied);
    EXPECT_NE(no->detail.find("book_red_paper"), std::string::npos) << no->detail;
  }
  // the arm also needs to know where the object is
  PlaceRequest unseen{"ruler_brown_wood", {0.15, -0.12}, 0.0};
  const auto no_seen = MakeExecutor("arm")->Check(*world_, unseen);
  ASSERT_TRUE(no_seen);
  EXPECT_EQ(no_seen->status, ExecutionStatus::kNotSeen);
  // nothing moved, no time passed
  EXPECT_EQ(world_->time_s(), t0);
  EXPECT_LT((world_->ArmJointPositions() - q0).norm(), 1e-12);
}

}  // namespace
}  // namespace hitf::planning
