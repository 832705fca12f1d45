#include <mujoco/mujoco.h>
#include <opencv2/imgproc.hpp>

#include "tests/sim/sim_fixture.h"

namespace hitf::sim {
namespace {

using testing::DefaultManifest;
using testing::Library;
using testing::Placements;

// the suite renders with the process's default backend ($HITF_GL or auto); Mesa is a setup
// dependency, so "no GL at all" is a failure here, not a skip
std::unique_ptr<Renderer> MakeRenderer(const World& world) {
  auto r = Renderer::Create(world, GlBackendFromEnvironment(GlBackend::kAuto));
  EXPECT_NE(r->backend(), GlBackend::kNone) << r->description();
  return r;
}

// signed distance from a world point to a MuJoCo primitive geom (ellipsoid: first-order estimate)
double SurfaceDistance(const mjModel* m, const mjData* d, int g, const Eigen::Vector3d& p_world) {
  const Eigen::Vector3d c(d->geom_xpos + 3 * g);
  Eigen::Matrix3d r;
  for (int i = 0; i < 9; ++i) r(i / 3, i % 3) = d->geom_xmat[9 * g + i];
  const Eigen::Vector3d q = r.transpose() * (p_world - c);
  const mjtNum* s = m->geom_size + 3 * g;
  auto box2 = [](double a, double b) {  // SDF of a 2-D box from per-axis excesses
    return std::hypot(std::max(a, 0.0), std::max(b, 0.0)) + std::min(std::max(a, b), 0.0);
  };
  switch (m->geom_type[g]) {
    case mjGEOM_BOX: {
      const Eigen::Vector3d e = q.cwiseAbs() - Eigen::Vector3d(s[0], s[1], s[2]);
      return e.cwiseMax(0.0).norm() + std::min(e.maxCoeff(), 0.0);
    }
    case mjGEOM_SPHERE: return q.norm() - s[0];
    case mjGEOM_CYLINDER: return box2(std::hypot(q.x(), q.y()) - s[0], std::abs(q.z()) - s[1]);
    case mjGEOM_CAPSULE: return (q - Eigen::Vector3d(0, 0, std::clamp(q.z(), -s[1], s[1]))).norm() - s[0];
    case mjGEOM_ELLIPSOID: {
      const Eigen::Vector3d k(s[0], s[1], s[2]);
      const double k0 = q.cwiseQuotient(k).norm(), k1 = q.cwiseQuotient(k.cwiseProduct(k)).norm();
      return k0 * (k0 - 1.0) / k1;
    }
    case mjGEOM_PLANE: return q.z();
  }
  return 1e9;
}

TEST(Renderer, ProducesRgbDepthAndSegmentationOfTheRequestedSize) {
  World world = World::Build(DefaultManifest(), Library());
  auto renderer = MakeRenderer(world);
  const Frame f = renderer->Render(world, "desk_rgbd", {true, true, true});
  EXPECT_EQ(f.rgb.cols, 640);
  EXPECT_EQ(f.rgb.rows, 480);
  EXPECT_EQ(f.rgb.type(), CV_8UC3);
  EXPECT_EQ(f.depth_m.type(), CV_32FC1);
  EXPECT_EQ(f.labels.type(), CV_32SC1);
  // a RealSense-like field of view
  const double hfov = 2 * std::atan(0.5 * f.camera.intrinsics.width / f.camera.intrinsics.fx) * 180 / M_PI;
  EXPECT_GT(hfov, 50);
  EXPECT_LT(hfov, 90);
  // most of the desk camera's view is the desk
  const int desk = 2;
  EXPECT_EQ(world.SegmentationLabels()[desk], "desk");
  EXPECT_GT(cv::countNonZero(f.labels == desk), 0.4 * f.labels.total());
  EXPECT_THROW(renderer->Render(world, "ceiling_cam"), InputError);
}

// every library object, placed on the desk, shows up in the desk camera's segmentation
TEST(Renderer, EveryLibraryObjectAppearsInTheSegmentation) {
  uint64_t seed = 200;
  for (const auto& names : testing::LibraryBatches(8)) {
    WorldOptions opt;
    opt.seed = seed++;
    opt.objects = Placements(names);
    World world = World::Build(DefaultManifest(), Library(), opt);
    auto renderer = MakeRenderer(world);
    const Frame f = renderer->Render(world, "desk_rgbd", {false, false, true});
    const auto& labels = world.SegmentationLabels();
    for (const auto& n : names) {
      const int id = int(std::find(labels.begin(), labels.end(), n) - labels.begin());
      ASSERT_LT(id, int(labels.size()));
      EXPECT_GT(cv::countNonZero(f.labels == id), 30) << n << " is not visible";
    }
  }
}

TEST(Renderer, DepthAgreesWithRayCastingWithinOneMillimetre) {
  World world = World::Build(DefaultManifest(), Library());
  auto renderer = MakeRenderer(world);
  const mjModel* m = world.model();
  for (const char* cam : {"desk_rgbd", "face", "overview"}) {
    SCOPED_TRACE(cam);
    const Frame f = renderer->Render(world, cam, {false, true, false});
    const CameraIntrinsics& k = f.camera.intrinsics;
    const Eigen::Vector3d origin = f.camera.T_world_cam.translation();
    int compared = 0;
    double worst = 0, worst_curved = 0;
    for (int v = 8; v < k.height - 8; v += 16) {
      for (int u = 8; u < k.width - 8; u += 16) {
        const float z = f.depth_m.at<float>(v, u);
        if (z <= 0) continue;
        // skip depth discontinuities, where a ray through the pixel centre may hit the other side
        bool edge = false;
        for (auto [du, dv] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
          edge = edge || std::abs(f.depth_m.at<float>(v + dv, u + du) - z) > 0.01;
        }
        if (edge) continue;
        const Eigen::Vector3d dir_cam = Deproject(k, u, v, 1.0).normalized();
        const Eigen::Vector3d dir = f.camera.T_world_cam.linear() * dir_cam;
        int geom = -1;
        const mjtNum dist = mj_ray(m, world.data(), origin.data(), dir.data(), nullptr, 1, -1, &geom);
        if (dist < 0) continue;
        if (m->geom_matid[geom] >= 0 && m->mat_rgba[4 * m->geom_matid[geom] + 3] < 1) continue;  // glass
        const double expected = dist * dir_cam.z();
        // flat surfaces render exactly; curved ones are tessellated by MuJoCo (numslices/numstacks)
        const bool flat = m->geom_type[geom] == mjGEOM_BOX || m->geom_type[geom] == mjGEOM_PLANE;
        (flat ? worst : worst_curved) = std::max(flat ? worst : worst_curved, std::abs(expected - z));
        compared += flat;
      }
    }
    // (the face camera sees mostly the user's head, which is curved: fewer flat points)
    EXPECT_GT(compared, std::string(cam) == "face" ? 100 : 200);
    EXPECT_LT(worst, 0.001) << "flat surfaces";
    EXPECT_LT(worst_curved, 0.005) << "tessellated curved surfaces";
  }
}

TEST(Renderer, DeprojectedObjectPixelsLieOnTheObjectGeometry) {
  World world = World::Build(DefaultManifest(), Library());
  auto renderer = MakeRenderer(world);
  const mjModel* m = world.model();
  const Frame f = renderer->Render(world, "desk_rgbd", {false, true, true});
  const auto& labels = world.SegmentationLabels();
  for (const auto& name : world.ObjectNames()) {
    SCOPED_TRACE(name);
    const int id = int(std::find(labels.begin(), labels.end(), name) - labels.begin());
    std::vector<int> geoms;
    for (int g = 0; g < m->ngeom; ++g) {
      if (world.LabelOfGeom(g) == id && m->geom_group[g] < 3) geoms.push_back(g);  // visible parts only
    }
    ASSERT_FALSE(geoms.empty());
    int checked = 0;
    double worst = 0;
    for (int v = 0; v < f.labels.rows; ++v) {
      for (int u = 0; u < f.labels.cols; ++u) {
        if (f.labels.at<int>(v, u) != id) continue;
        const Eigen::Vector3d p = f.camera.T_world_cam * Deproject(f.camera.intrinsics, u, v, f.depth_m.at<float>(v, u));
        double best = 1e9;
        for (int g : geoms) best = std::min(best, std::abs(SurfaceDistance(m, world.data(), g, p)));
        worst = std::max(worst, best);
        ++checked;
      }
    }
    EXPECT_GT(checked, 30);
    EXPECT_LT(worst, 0.005);
  }
}

TEST(Renderer, DimLightingRendersMeasurablyDarker) {
  World world = World::Build(DefaultManifest(), Library());
  auto renderer = MakeRenderer(world);
  for (const char* cam : {"desk_rgbd", "face", "overview"}) {
    SCOPED_TRACE(cam);
    world.SetLighting("bright");
    const double bright = cv::mean(renderer->Render(world, cam, {true, false, false}).rgb)[0];
    world.SetLighting("dim");
    const double dim = cv::mean(renderer->Render(world, cam, {true, false, false}).rgb)[0];
    EXPECT_LT(dim, 0.7 * bright) << "bright " << bright << " dim " << dim;
  }
}

TEST(Renderer, FaceCameraSeesTheSeatedUserAndTheirFaceTexture) {
  World world = World::Build(DefaultManifest(), Library());
  auto renderer = MakeRenderer(world);
  const int user = 4;
  ASSERT_EQ(world.SegmentationLabels()[user], "user");
  const Frame seated = renderer->Render(world, "face", {true, false, true});
  EXPECT_GT(cv::countNonZero(seated.labels == user), 0.1 * seated.labels.total());

  FaceAppearance other;
  other.seed = 9;
  other.skin = {0.4f, 0.28f, 0.2f};
  other.glasses = true;
  world.SetFaceAppearance(other);
  const Frame repainted = renderer->Render(world, "face", {true, false, false});
  cv::Mat diff;
  cv::absdiff(seated.rgb, repainted.rgb, diff);
  EXPECT_GT(cv::mean(diff, seated.labels == user)[0], 10.0) << "the face texture did not change the image";

  world.SetUserPresent(false);
  const Frame empty = renderer->Render(world, "face", {false, false, true});
  EXPECT_EQ(cv::countNonZero(empty.labels == user), 0);
}

TEST(Renderer, TwoRenderersLiveSideBySideAndOutliveEachOther) {
  World a = World::Build(DefaultManifest(), Library());
  WorldOptions opt;
  opt.seed = 11;
  World b = World::Build(DefaultManifest(), Library(), opt);
  auto ra = MakeRenderer(a);
  auto rb = MakeRenderer(b);
  const Frame fa = ra->Render(a, "desk_rgbd", {true, false, false});
  const Frame fb = rb->Render(b, "desk_rgbd", {true, false, false});
  EXPECT_GT(cv::norm(fa.rgb, fb.rgb, cv::NORM_L1), 0.0) << "different layouts render differently";
  EXPECT_THROW(ra->Render(b, "desk_rgbd"), std::logic_error) << "a renderer is bound to its world";
  ra.reset();
  const Frame again = rb->Render(b, "desk_rgbd", {true, false, false});
  EXPECT_EQ(cv::norm(again.rgb, fb.rgb, cv::NORM_L1), 0.0) << "the surviving renderer still works";
}

TEST(Renderer, NoneBackendGivesCameraModelsWithoutImages) {
  World world = World::Build(DefaultManifest(), Library());
  auto renderer = Renderer::Create(world, GlBackend::kNone);
  EXPECT_EQ(renderer->backend(), GlBackend::kNone);
  const Frame f = renderer->Render(world, "desk_rgbd", {true, true, true});
  EXPECT_TRUE(f.rgb.empty());
  EXPECT_TRUE(f.depth_m.empty());
  EXPECT_EQ(f.camera.intrinsics.width, 640);
}

TEST(Renderer, ProjectionInvertsDeprojection) {
  CameraIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = k.fy = 600;
  k.cx = 319.5;
  k.cy = 239.5;
  const Eigen::Vector3d p = Deproject(k, 100.25, 400.5, 1.3);
  EXPECT_NEAR(p.z(), 1.3, 1e-12);
  const Eigen::Vector2d uv = Project(k, p);
  EXPECT_NEAR(uv.x(), 100.25, 1e-9);
  EXPECT_NEAR(uv.y(), 400.5, 1e-9);
}

TEST(GlBackend, ParsesNamesAndRejectsOthers) {
  EXPECT_EQ(ParseGlBackend("egl"), GlBackend::kEgl);
  EXPECT_EQ(ParseGlBackend("osmesa"), GlBackend::kOsmesa);
  EXPECT_EQ(ParseGlBackend("none"), GlBackend::kNone);
  EXPECT_EQ(ParseGlBackend("auto"), GlBackend::kAuto);
  EXPECT_THROW(ParseGlBackend("vulkan"), InputError);
  EXPECT_EQ(GlBackendName(GlBackend::kOsmesa), "osmesa");
}

}  // namespace
}  // namespace hitf::sim

namespace hitf::sim {
namespace {

TEST(Renderer, FaceConditionsTurnTheHeadAndRaiseOccludersOnlyForTheFaceCamera) {
  World world = World::Build(DefaultManifest(), Library());
  auto renderer = MakeRenderer(world);
  world.SetFaceAppearance(SyntheticFace(5));
  const auto front = world.FaceBoxPx("face");
  ASSERT_TRUE(front.has_value());
  const Frame face0 = renderer->Render(world, "face", {true, false, false});
  const Frame desk0 = renderer->Render(world, "desk_rgbd", {true, false, false});
  const uint64_t revision = world.revision();

  FaceConditions c;
  c.yaw_deg = 30;
  c.pitch_deg = 10;
  c.smile = 1;
  c.occluder = FaceOccluder::kHand;
  c.occlusion = 0.5;
  world.SetFaceConditions(c);
  const auto turned = world.FaceBoxPx("face");
  ASSERT_TRUE(turned.has_value());
  // the face is painted on the head, which turns about its centre: the box (the head's outline
  // seen from the camera) stays on the head and the face moves inside it
  auto iou = [](const std::array<double, 4>& a, const std::array<double, 4>& b) {
    const double w = std::max(0.0, std::min(a[2], b[2]) - std::max(a[0], b[0])), h = std::max(0.0, std::min(a[3], b[3]) - std::max(a[1], b[1]));
    return w * h / ((a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - w * h);
  };
  EXPECT_GT(iou(*front, *turned), 0.8) << "the face box left the head when it turned";
  EXPECT_GT(front->at(2) - front->at(0), 80.0) << "the head is too small in the face camera";
  const Frame face1 = renderer->Render(world, "face", {true, false, false});
  const Frame desk1 = renderer->Render(world, "desk_rgbd", {true, false, false});
  cv::Mat diff;
  cv::absdiff(face0.rgb, face1.rgb, diff);
  EXPECT_GT(cv::mean(diff)[0], 2.0) << "the face camera did not see the change";
  cv::absdiff(desk0.rgb, desk1.rgb, diff);
  EXPECT_LT(cv::mean(diff)[0], 0.05) << "the desk camera saw the head or the hand";
  EXPECT_EQ(world.revision(), revision) << "face-only changes must leave the desk's revision alone";

  world.SetUserPresent(false);
  EXPECT_FALSE(world.FaceBoxPx("face").has_value());
  const Frame empty = renderer->Render(world, "face", {false, false, true});
  EXPECT_EQ(cv::countNonZero(empty.labels == 4), 0) << "the occluder stayed in view with the seat empty";
}

TEST(Faces, SyntheticFacesDifferAndLookAlikesShareTheirLook) {
  const FaceAppearance a = SyntheticFace(1), b = SyntheticFace(2), like = LookAlikeFace(a, 99);
  EXPECT_EQ(SyntheticFace(1).skin, a.skin);
  EXPECT_EQ(like.skin, a.skin);
  EXPECT_EQ(like.hair, a.hair);
  cv::Mat diff;
  cv::absdiff(PaintFace(a, 128), PaintFace(like, 128), diff);
  EXPECT_GT(cv::mean(diff)[0], 1.0) << "a look-alike must still have its own features";
  cv::absdiff(PaintFace(a, 128), PaintFace(b, 128), diff);
  EXPECT_GT(cv::mean(diff)[0], 1.0);
  FaceConditions smile;
  smile.smile = 1;
  smile.mouth_open = 0.5;
  cv::absdiff(PaintFace(a, 128), PaintFace(a, 128, smile), diff);
  EXPECT_GT(cv::countNonZero(diff.reshape(1) > 30), 20) << "the expression did not change the texture";
  std::mt19937_64 rng(3);
  int occluded = 0, turned = 0;
  for (int i = 0; i < 400; ++i) {
    const auto c = SampleFaceConditions(rng);
    EXPECT_LE(std::abs(c.yaw_deg), 30.0);
    EXPECT_LE(std::abs(c.pitch_deg), 15.0);
    occluded += c.occluder != FaceOccluder::kNone;
    turned += std::abs(c.yaw_deg) > 15;
  }
  EXPECT_NEAR(occluded / 400.0, 0.15, 0.06);
  EXPECT_NEAR(turned / 400.0, 0.5, 0.1);
}

}  // namespace
}  // namespace hitf::sim
