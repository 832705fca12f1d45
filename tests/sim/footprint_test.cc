// Oriented footprints (overlap by separating axes, reach, containment on the desk) and parking
// objects off the desk.
#include <cmath>

#include "tests/sim/sim_fixture.h"

namespace hitf::sim {
namespace {

using testing::DefaultManifest;
using testing::Library;

Footprint Rect(double x, double y, double hx, double hy, double yaw_deg) {
  Footprint f;
  f.center_xy_m = {x, y};
  f.half_extents_m = {hx, hy};
  f.yaw_rad = yaw_deg * M_PI / 180;
  return f;
}

TEST(Footprint, OverlapFollowsTheRectanglesNotTheirCircles) {
  const Footprint bar = Rect(0, 0, 0.15, 0.01, 0);  // a ruler along x
  EXPECT_TRUE(bar.Overlaps(Rect(0.1, 0, 0.02, 0.02, 0)));
  EXPECT_FALSE(bar.Overlaps(Rect(0, 0.04, 0.02, 0.02, 0)));         // beside it, 1 cm apart
  EXPECT_TRUE(bar.Overlaps(Rect(0, 0.04, 0.02, 0.02, 0), 0.011));  // ... but not with 1.1 cm clearance
  EXPECT_TRUE(bar.Overlaps(Rect(0, 0.04, 0.02, 0.02, 0), 0.011) == Rect(0, 0.04, 0.02, 0.02, 0).Overlaps(bar, 0.011));
  // turned by 90 degrees the ruler reaches the square above it
  EXPECT_TRUE(Rect(0, 0, 0.15, 0.01, 90).Overlaps(Rect(0, 0.1, 0.02, 0.02, 0)));
  // a diamond next to a square corner: the circles would overlap, the shapes do not
  EXPECT_FALSE(Rect(0, 0, 0.05, 0.05, 0).Overlaps(Rect(0.12, 0.12, 0.05, 0.05, 45)));
  EXPECT_NEAR(bar.Reach({1, 0}), 0.15, 1e-12);
  EXPECT_NEAR(bar.Reach({0, 1}), 0.01, 1e-12);
  EXPECT_NEAR(Rect(0, 0, 0.15, 0.01, 90).Reach({0, 1}), 0.15, 1e-12);
}

TEST(Footprint, TheDeskContainsAFootprintOnlyWhollyInsideItsMargin) {
  const Desk& desk = DefaultManifest().desk;
  const double x_edge = desk.center_xy_m.x() + desk.size_xy_m.x() / 2;
  EXPECT_TRUE(desk.Contains(Rect(desk.center_xy_m.x(), desk.center_xy_m.y(), 0.05, 0.05, 30)));
  EXPECT_FALSE(desk.Contains(Rect(x_edge - 0.04, desk.center_xy_m.y(), 0.05, 0.01, 0)));  // pokes out
  EXPECT_TRUE(desk.Contains(Rect(x_edge - 0.04, desk.center_xy_m.y(), 0.05, 0.01, 90)));  // turned, it fits
  EXPECT_FALSE(desk.Contains(Rect(x_edge - 0.04, desk.center_xy_m.y(), 0.01, 0.01, 0), 0.05));  // inside, not inside the margin
}

TEST(Footprint, AnObjectsFootprintMatchesItsLibraryBox) {
  const ObjectInfo& ruler = Library().Get("ruler_brown_wood");
  const Footprint f = ruler.FootprintAt({0.1, 0.2}, M_PI / 2);
  EXPECT_NEAR(f.half_extents_m.x(), ruler.size_m[0] / 2, 1e-12);
  EXPECT_NEAR(f.half_extents_m.y(), ruler.size_m[1] / 2, 1e-12);
  EXPECT_NEAR(f.Reach({0, 1}), ruler.size_m[0] / 2, 1e-9);  // long side along y after a quarter turn
  EXPECT_LE((f.center_xy_m - Eigen::Vector2d(0.1, 0.2)).norm(), ruler.FootprintRadius());
}

TEST(World, ParkedObjectsLeaveTheDeskAndEveryView) {
  WorldOptions opt;
  opt.seed = 3;
  opt.objects = testing::Placements({"cup_white_ceramic", "pen_blue_plastic"});
  World world = World::Build(DefaultManifest(), Library(), opt);
  world.ParkObject("cup_white_ceramic");
  EXPECT_TRUE(world.Step(250));
  const auto cup = world.ObjectStateOf("cup_white_ceramic");
  EXPECT_FALSE(cup.on_desk);
  EXPECT_FALSE(cup.region.has_value());
  EXPECT_TRUE(cup.upright);  // at rest on the floor, not tumbling
  EXPECT_TRUE(world.ObjectStateOf("pen_blue_plastic").on_desk);
  // and back onto the desk
  const double pen_x = world.ObjectStateOf("pen_blue_plastic").position_world_m.x();
  world.SetObjectPose("cup_white_ceramic", {pen_x > 0 ? -0.3 : 0.3, 0.0}, 0);
  EXPECT_TRUE(world.Step(250));
  EXPECT_TRUE(world.ObjectStateOf("cup_white_ceramic").on_desk);
  EXPECT_THROW(world.ParkObject("no_such_object"), InputError);
}

}  // namespace
}  // namespace hitf::sim
