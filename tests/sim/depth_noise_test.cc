// The structured-light depth errors: axial noise of the documented size, dropouts at edges and on
// glass and metal, repeatable from the seed, off when disabled.
#include <cmath>

#include "tests/sim/sim_fixture.h"

namespace hitf::sim {
namespace {

using testing::DefaultManifest;
using testing::Library;

struct Rendered {
  World world;
  Frame frame;
};

Rendered DefaultDesk() {
  WorldOptions wo;
  wo.seed = 4;
  Rendered r{World::Build(DefaultManifest(), Library(), wo), {}};
  auto renderer = Renderer::Create(r.world, GlBackendFromEnvironment(GlBackend::kAuto));
  EXPECT_NE(renderer->backend(), GlBackend::kNone) << renderer->description();
  r.frame = renderer->Render(r.world, "desk_rgbd", {false, true, true});
  return r;
}

TEST(DepthNoise, NoiseDropoutsAndMaterialsAsDocumented) {
  const Rendered r = DefaultDesk();
  ASSERT_FALSE(r.frame.depth_m.empty());
  Frame noisy = r.frame;
  noisy.depth_m = r.frame.depth_m.clone();
  DepthNoise noise({}, 9);
  noise.Apply(r.world, noisy);
  const auto& labels = r.world.SegmentationLabels();
  const int desk = int(std::find(labels.begin(), labels.end(), "desk") - labels.begin());
  // per pixel kind: the desk's flat inside (error statistics), glass, metal and plastic objects (dropouts)
  double sum2 = 0, z_sum = 0;
  int desk_n = 0;
  std::map<std::string, std::array<int, 2>> dropouts;  // material -> (dropped, pixels)
  for (int v = 2; v < r.frame.depth_m.rows - 2; ++v) {
    for (int u = 2; u < r.frame.depth_m.cols - 2; ++u) {
      const float z = r.frame.depth_m.at<float>(v, u), zn = noisy.depth_m.at<float>(v, u);
      const int l = r.frame.labels.at<int>(v, u);
      if (l == desk && std::abs(r.frame.depth_m.at<float>(v, u + 2) - z) < 0.005 && std::abs(r.frame.depth_m.at<float>(v + 2, u) - z) < 0.005 &&
          r.frame.labels.at<int>(v, u + 2) == desk && r.frame.labels.at<int>(v + 2, u) == desk && r.frame.labels.at<int>(v, u - 2) == desk &&
          r.frame.labels.at<int>(v - 2, u) == desk) {
        if (zn > 0) sum2 += double(zn - z) * (zn - z), z_sum += z, ++desk_n;
      }
      if (const auto* info = r.world.library().Find(labels[size_t(l)])) {
        auto& d = dropouts[info->material];
        d[0] += zn == 0;
        ++d[1];
      }
    }
  }
  ASSERT_GT(desk_n, 10000);
  const DepthNoiseOptions o;
  const double z = z_sum / desk_n, expected = o.sigma_base_m + o.sigma_quad_per_m * (z - o.sigma_offset_m) * (z - o.sigma_offset_m);
  EXPECT_NEAR(std::sqrt(sum2 / desk_n), expected, 0.1 * expected);
  auto rate = [&](const std::string& material) { return double(dropouts[material][0]) / dropouts[material][1]; };
  ASSERT_GT(dropouts["glass"][1], 200);
  ASSERT_GT(dropouts["metal"][1], 200);
  ASSERT_GT(dropouts["plastic"][1], 200);
  EXPECT_NEAR(rate("glass"), o.glass_dropout, 0.1);
  EXPECT_NEAR(rate("metal"), o.metal_dropout, 0.1);
  EXPECT_LT(rate("plastic"), 0.2);  // their edges only (a large share of a small object)
  EXPECT_GT(rate("glass"), 3 * rate("plastic"));
}

TEST(DepthNoise, TheSameSeedGivesTheSameNoiseAndDisabledChangesNothing) {
  const Rendered r = DefaultDesk();
  Frame a = r.frame, b = r.frame, c = r.frame, off = r.frame;
  a.depth_m = r.frame.depth_m.clone(), b.depth_m = r.frame.depth_m.clone(), c.depth_m = r.frame.depth_m.clone(), off.depth_m = r.frame.depth_m.clone();
  DepthNoise(DepthNoiseOptions{}, 3).Apply(r.world, a);
  DepthNoise(DepthNoiseOptions{}, 3).Apply(r.world, b);
  DepthNoise(DepthNoiseOptions{}, 4).Apply(r.world, c);
  DepthNoise(DepthNoiseOptions{.enabled = false}, 3).Apply(r.world, off);
  EXPECT_EQ(cv::countNonZero(a.depth_m != b.depth_m), 0);
  EXPECT_GT(cv::countNonZero(a.depth_m != c.depth_m), 1000);
  EXPECT_EQ(cv::countNonZero(off.depth_m != r.frame.depth_m), 0);
  Frame unlabelled = r.frame;
  unlabelled.labels.release();
  EXPECT_THROW(DepthNoise({}, 1).Apply(r.world, unlabelled), std::invalid_argument);
}

}  // namespace
}  // namespace hitf::sim
