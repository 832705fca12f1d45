// The embedded backend's geometry on synthetic frames: height above the desk plane, depth-plane
// segmentation (tall, flat and no-return objects; neighbours kept apart) and anchoring.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "perception/internal/desk_vision.h"

namespace hitf::perception::internal {
namespace {

constexpr double kCameraHeightM = 1.1;

geometry::Desk TestDesk() {
  geometry::Desk desk;
  desk.center_xy_m = {0, 0};
  desk.size_xy_m = {1.0, 0.7};
  desk.top_z_m = 0.75;
  return desk;
}

// a camera 1.1 m above the desk centre looking straight down, a bare grey desk filling the view's
// middle; `noise_m` of Gaussian depth noise (seeded)
RgbdFrame BareDesk(double noise_m = 0) {
  RgbdFrame f;
  auto& k = f.camera.intrinsics;
  k.width = 640, k.height = 480, k.fx = 600, k.fy = 600, k.cx = 319.5, k.cy = 239.5;
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  f.camera.T_world_cam.linear() = r;
  f.camera.T_world_cam.translation() = Eigen::Vector3d(0, 0, 0.75 + kCameraHeightM);
  f.rgb = cv::Mat(480, 640, CV_8UC3, cv::Scalar(140, 120, 90));
  f.depth_m = cv::Mat(480, 640, CV_32FC1, cv::Scalar(kCameraHeightM));
  if (noise_m > 0) {
    std::mt19937 rng(7);
    std::normal_distribution<float> n(0, float(noise_m));
    for (int v = 0; v < 480; ++v) {
      for (int u = 0; u < 640; ++u) f.depth_m.at<float>(v, u) += n(rng);
    }
  }
  return f;
}

// raises a rectangle of the image by `height_m` (0 depth where `no_return`)
void Put(RgbdFrame& f, const cv::Rect& r, double height_m, bool no_return = false) {
  f.depth_m(r) -= height_m;
  if (no_return) f.depth_m(r).setTo(0);
  f.rgb(r).setTo(cv::Scalar(200, 30, 30));
}

TEST(DeskVision, HeightIsMeasuredFromTheDeskPlaneAndOffTheDeskIsMarked) {
  RgbdFrame f = BareDesk();
  Put(f, {300, 200, 40, 40}, 0.05);
  const cv::Mat h = HeightAboveDesk(f, TestDesk());
  EXPECT_NEAR(h.at<float>(220, 320), 0.05, 1e-4);
  EXPECT_NEAR(h.at<float>(100, 100), 0.0, 1e-4);
  f.depth_m.at<float>(100, 100) = 0;
  f.depth_m(cv::Rect(400, 100, 20, 20)).setTo(0);
  // the view reaches 0.58 m either side at the desk: x = 0.55 m is off the 1.0 m wide desk
  const cv::Mat h2 = HeightAboveDesk(f, TestDesk());
  EXPECT_TRUE(std::isinf(h2.at<float>(240, 639)) && h2.at<float>(240, 639) < 0);
  EXPECT_NEAR(h2.at<float>(100, 100), 0.0, 1e-4);  // one dropout is healed by the median
  EXPECT_TRUE(std::isnan(h2.at<float>(110, 410)));  // a blob of them stays without a return
}

TEST(DeskVision, SegmentsTallFlatAndNoReturnObjectsAndKeepsNeighboursApart) {
  RgbdFrame f = BareDesk(0.002);
  Put(f, {100, 100, 60, 40}, 0.08);                 // a cup
  Put(f, {170, 100, 60, 40}, 0.08);                 // a neighbour 10 px (1.8 cm) away
  Put(f, {300, 300, 120, 14}, 0.003);               // a ruler, 3 mm under 2 mm of noise
  Put(f, {450, 150, 40, 40}, 0.06, true);           // glass: no return at all
  const cv::Mat h = HeightAboveDesk(f, TestDesk());
  const auto segments = SegmentDesk(f, TestDesk(), h);
  ASSERT_EQ(segments.size(), 4u);
  auto covering = [&](int u, int v) {
    int n = 0;
    for (const auto& s : segments) n += s.box.contains({u, v}) && s.mask.at<uchar>(v - s.box.y, u - s.box.x);
    return n;
  };
  EXPECT_EQ(covering(130, 120), 1);
  EXPECT_EQ(covering(200, 120), 1);
  EXPECT_EQ(covering(360, 307), 1);
  EXPECT_EQ(covering(470, 170), 1);
  EXPECT_EQ(covering(50, 400), 0);  // bare desk
}

TEST(DeskVision, AnchoringPutsTheFootprintUnderTheObject) {
  RgbdFrame f = BareDesk();
  Put(f, {320, 240, 60, 30}, 0.05);
  const cv::Mat h = HeightAboveDesk(f, TestDesk());
  const auto segments = SegmentDesk(f, TestDesk(), h);
  ASSERT_EQ(segments.size(), 1u);
  Detection d;
  ASSERT_TRUE(AnchorOnDesk(f, TestDesk(), segments[0].box, segments[0].mask, &d));
  // the top is at 1.05 m from the camera: pixel (u, v) -> x = (u - cx) / fx * 1.05
  const double x = (349.5 - 319.5) / 600 * 1.05, y = -(254.5 - 239.5) / 600 * 1.05;
  EXPECT_NEAR(d.position_world_m.x(), x, 0.003);
  EXPECT_NEAR(d.position_world_m.y(), y, 0.003);
  EXPECT_DOUBLE_EQ(d.position_world_m.z(), 0.75);
  const double long_side = 2 * std::max(d.footprint.half_extents_m.x(), d.footprint.half_extents_m.y());
  EXPECT_NEAR(long_side, 60 / 600.0 * 1.05, 0.006);
  // a mask with no depth returns cannot be anchored
  RgbdFrame blind = f;
  blind.depth_m(segments[0].box).setTo(0);
  EXPECT_FALSE(AnchorOnDesk(blind, TestDesk(), segments[0].box, segments[0].mask, &d));
}

TEST(DeskVision, CropsFollowTheDocumentedLayout) {
  RgbdFrame f = BareDesk();
  Put(f, {300, 200, 40, 40}, 0.06);
  const cv::Mat h = HeightAboveDesk(f, TestDesk());
  const auto segments = SegmentDesk(f, TestDesk(), h);
  ASSERT_EQ(segments.size(), 1u);
  std::vector<float> crop(size_t(kCropChannels) * kCropSize * kCropSize);
  MakeCrop(f, h, segments[0], crop.data());
  const size_t plane = size_t(kCropSize) * kCropSize, centre = size_t(kCropSize / 2) * kCropSize + kCropSize / 2;
  EXPECT_NEAR(crop[0 * plane + centre], 200 / 255.0, 0.02);                    // red
  EXPECT_NEAR(crop[3 * plane + centre], 0.06 / kCropHeightScaleM, 0.01);       // height
  EXPECT_NEAR(crop[4 * plane + centre], 1.0, 1e-6);                            // inside the mask
  EXPECT_NEAR(crop[4 * plane + 0], 0.0, 1e-6);                                 // the corner is not
  const double side_m = (40 * 1.15 + 4) * 1.04 / 600;
  EXPECT_NEAR(crop[5 * plane + 7], side_m / kCropSideScaleM, 0.01);            // the square's size
  EXPECT_THROW(MakeCrop(RgbdFrame{}, h, segments[0], crop.data()), std::exception);
}

TEST(DeskVision, FramesOfTheWrongKindAreMisuse) {
  RgbdFrame f = BareDesk();
  f.depth_m.convertTo(f.depth_m, CV_64F);
  EXPECT_THROW(HeightAboveDesk(f, TestDesk()), std::invalid_argument);
  RgbdFrame g = BareDesk();
  g.camera.intrinsics.width = 320;
  EXPECT_THROW(HeightAboveDesk(g, TestDesk()), std::invalid_argument);
}

TEST(FitFootprint, StrayPointsDoNotWidenIt) {
  // a 10 x 4 cm rectangle turned 30 degrees, sampled on a grid, and 1 % stray points 6 cm off
  const double yaw = M_PI / 6;
  const Eigen::Vector2d c(0.1, -0.05), ax(std::cos(yaw), std::sin(yaw)), ay(-std::sin(yaw), std::cos(yaw));
  std::vector<cv::Point2f> xy;
  for (double u = -0.05; u <= 0.05 + 1e-9; u += 0.002)
    for (double v = -0.02; v <= 0.02 + 1e-9; v += 0.002) {
      const Eigen::Vector2d p = c + u * ax + v * ay;
      xy.emplace_back(float(p.x()), float(p.y()));
    }
  const size_t inside = xy.size();
  for (size_t k = 0; k < inside / 200; ++k) {
    const Eigen::Vector2d p = c + (0.05 + 0.06) * ax;
    xy.emplace_back(float(p.x()), float(p.y()));
  }
  const geometry::Footprint f = FitFootprint(xy);
  EXPECT_LT((f.center_xy_m - c).norm(), 0.003);
  const double long_half = f.half_extents_m.maxCoeff(), short_half = f.half_extents_m.minCoeff();
  EXPECT_NEAR(long_half, 0.05, 0.003);
  EXPECT_NEAR(short_half, 0.02, 0.003);
  geometry::Footprint truth{c, {0.05, 0.02}, yaw};
  EXPECT_GT(FootprintIoU(f, truth), 0.9);
  EXPECT_THROW(FitFootprint({{0, 0}, {1, 1}}), std::invalid_argument);
}

TEST(FootprintIoU, IsOneForTheSameAThirdForAHalfShiftAndZeroApart) {
  const geometry::Footprint a{{0, 0}, {0.05, 0.05}, 0};
  EXPECT_NEAR(FootprintIoU(a, a), 1.0, 1e-6);
  geometry::Footprint b = a;
  b.center_xy_m = {0.05, 0};  // half of each covers half of the other: 1/2 / (2 - 1/2)
  EXPECT_NEAR(FootprintIoU(a, b), 1.0 / 3.0, 1e-4);
  b.yaw_rad = M_PI / 2;  // a square turned a quarter is the same square
  EXPECT_NEAR(FootprintIoU(a, b), 1.0 / 3.0, 1e-4);
  b.center_xy_m = {0.5, 0};
  EXPECT_EQ(FootprintIoU(a, b), 0.0);
  geometry::Footprint empty;
  EXPECT_EQ(FootprintIoU(a, empty), 0.0);
}

}  // namespace
}  // namespace hitf::perception::internal
