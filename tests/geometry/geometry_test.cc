// Desk geometry: footprints, regions and the pinhole camera.
#include <gtest/gtest.h>

#include "geometry/geometry.h"

namespace hitf::geometry {
namespace {

TEST(Geometry, FootprintContainsOverlapsAndReaches) {
  Footprint f;
  f.center_xy_m = {0.1, 0.2};
  f.half_extents_m = {0.05, 0.01};
  f.yaw_rad = M_PI / 2;  // the long side along world y
  EXPECT_TRUE(f.Contains({0.1, 0.24}));
  EXPECT_FALSE(f.Contains({0.14, 0.2}));
  EXPECT_TRUE(f.Contains({0.115, 0.2}, 0.01));
  EXPECT_NEAR(f.Reach({0, 1}), 0.05, 1e-12);
  Footprint g = f;
  g.center_xy_m = {0.125, 0.2};
  EXPECT_FALSE(f.Overlaps(g));
  EXPECT_TRUE(f.Overlaps(g, 0.01));
}

TEST(Geometry, DeskRegionsAndContainment) {
  Desk desk;
  desk.regions = {{'A', {-0.3, 0.2}, {-0.5, 0.0}, {0.0, 0.35}}, {'B', {0.3, 0.2}, {0.0, 0.0}, {0.5, 0.35}}};
  EXPECT_EQ(desk.RegionAt(-0.2, 0.1), 'A');
  EXPECT_EQ(desk.RegionAt(0.2, 0.1), 'B');
  EXPECT_FALSE(desk.RegionAt(0.7, 0.1).has_value());
  EXPECT_TRUE(desk.Contains(0.45, 0.3));
  EXPECT_FALSE(desk.Contains(0.45, 0.3, 0.06));
  EXPECT_EQ(desk.LetterToCoord().at('B'), Eigen::Vector3d(0.3, 0.2, 0.75));
  EXPECT_EQ(desk.Region('C'), nullptr);
}

TEST(Geometry, ProjectUndoesDeproject) {
  CameraIntrinsics k;
  k.width = 640, k.height = 480, k.fx = 600, k.fy = 610, k.cx = 319.5, k.cy = 239.5;
  const Eigen::Vector3d p = Deproject(k, 100.25, 400.5, 1.3);
  EXPECT_NEAR(p.z(), 1.3, 1e-12);
  const Eigen::Vector2d uv = Project(k, p);
  EXPECT_NEAR(uv.x(), 100.25, 1e-9);
  EXPECT_NEAR(uv.y(), 400.5, 1e-9);
}

}  // namespace
}  // namespace hitf::geometry
