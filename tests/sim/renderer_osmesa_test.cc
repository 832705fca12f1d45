// The OSMesa backend in a process of its own (a process holds one GL library).
#include "tests/sim/sim_fixture.h"

namespace hitf::sim {
namespace {

TEST(OsmesaRenderer, RendersTheDeskAndRefusesToSwitchToEgl) {
  World world = World::Build(testing::DefaultManifest(), testing::Library());
  auto renderer = Renderer::Create(world, GlBackend::kOsmesa);
  ASSERT_EQ(renderer->backend(), GlBackend::kOsmesa);
  EXPECT_NE(renderer->description().find("osmesa"), std::string::npos);
  const Frame f = renderer->Render(world, "desk_rgbd", {true, true, true});
  ASSERT_EQ(f.rgb.rows, 480);
  EXPECT_GT(cv::countNonZero(f.labels == 2), 0.4 * f.labels.total());
  cv::Scalar mean, stddev;
  cv::meanStdDev(f.rgb, mean, stddev);
  EXPECT_GT(stddev[0], 10.0) << "the image is flat";
  EXPECT_THROW(Renderer::Create(world, GlBackend::kEgl), std::runtime_error);
}

}  // namespace
}  // namespace hitf::sim
