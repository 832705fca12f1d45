#include <cstring>

#include <mujoco/mujoco.h>

#include "tests/sim/sim_fixture.h"

namespace hitf::sim {
namespace {

using testing::DefaultManifest;
using testing::Library;
using testing::Placements;

std::vector<double> Qpos(const World& w) {
  const mjModel* m = w.model();
  const mjData* d = w.data();
  return std::vector<double>(d->qpos, d->qpos + m->nq);
}

TEST(World, DefaultSceneBuildsWithItsObjectsRestingOnTheDesk) {
  World world = World::Build(DefaultManifest(), Library());
  EXPECT_EQ(world.ObjectNames().size(), DefaultManifest().objects.size());
  EXPECT_TRUE(world.Step(500));
  for (const auto& s : world.ObjectStates()) {
    SCOPED_TRACE(s.name);
    EXPECT_TRUE(s.on_desk);
    EXPECT_TRUE(s.upright);
    EXPECT_TRUE(s.region.has_value());
    EXPECT_NEAR(s.position_world_m.z(), DefaultManifest().desk.top_z_m, 0.01);
  }
}

// every library object, in batches that fit the desk, settles on the desk without warnings
TEST(World, EveryLibraryObjectLoadsAndRestsStably) {
  uint64_t seed = 100;
  for (const auto& names : testing::LibraryBatches(8)) {
    WorldOptions opt;
    opt.seed = seed++;
    opt.objects = Placements(names);
    World world = World::Build(DefaultManifest(), Library(), opt);
    const auto before = world.ObjectStates();
    EXPECT_TRUE(world.Step(1000));  // 2 s
    const auto after = world.ObjectStates();
    for (size_t i = 0; i < after.size(); ++i) {
      SCOPED_TRACE(after[i].name);
      EXPECT_TRUE(after[i].on_desk);
      EXPECT_TRUE(after[i].upright);
      EXPECT_LT((after[i].position_world_m - before[i].position_world_m).norm(), 0.01) << "object drifted";
    }
  }
}

TEST(World, SameSeedSameWorldAndSameStateAfterSteps) {
  WorldOptions opt;
  opt.seed = 42;
  World a = World::Build(DefaultManifest(), Library(), opt);
  World b = World::Build(DefaultManifest(), Library(), opt);
  EXPECT_EQ(a.mjcf(), b.mjcf());
  EXPECT_EQ(Qpos(a), Qpos(b));
  // drive the arm so the comparison covers actuated dynamics too
  for (World* w : {&a, &b}) {
    for (int i = 0; i < w->model()->nu; ++i) w->data()->ctrl[i] += 0.2;
    w->Step(400);
  }
  const auto qa = Qpos(a), qb = Qpos(b);
  ASSERT_EQ(qa.size(), qb.size());
  EXPECT_EQ(std::memcmp(qa.data(), qb.data(), qa.size() * sizeof(double)), 0);

  opt.seed = 43;
  World c = World::Build(DefaultManifest(), Library(), opt);
  EXPECT_NE(a.mjcf(), c.mjcf()) << "a different seed must give a different layout";
}

TEST(World, FixedPosesAreHonouredAndGroundTruthReportsRegions) {
  const auto coords = DefaultManifest().desk.LetterToCoord();
  WorldOptions opt;
  opt.objects = {{"cup_white_ceramic", Eigen::Vector2d(coords.at('A').head<2>()), 0.0},
                 {"book_red_paper", Eigen::Vector2d(coords.at('I').head<2>()), 90.0},
                 {"pen_blue_plastic", std::nullopt, std::nullopt}};
  World world = World::Build(DefaultManifest(), Library(), opt);
  EXPECT_EQ(world.ObjectStateOf("cup_white_ceramic").region, 'A');
  const ObjectState book = world.ObjectStateOf("book_red_paper");
  EXPECT_EQ(book.region, 'I');
  EXPECT_NEAR(book.yaw_rad, M_PI / 2, 0.02);
  world.SetObjectPose("cup_white_ceramic", coords.at('E').head<2>(), 0.3);
  world.Step(100);
  EXPECT_EQ(world.ObjectStateOf("cup_white_ceramic").region, 'E');
  EXPECT_THROW(world.ObjectStateOf("mug_green_ceramic"), InputError);
}

TEST(World, ArmHoldsItsHomePoseAndTheUserMoves) {
  World world = World::Build(DefaultManifest(), Library());
  const mjModel* m = world.model();
  const int j2 = mj_name2id(m, mjOBJ_JOINT, "arm/j2_shoulder");
  ASSERT_GE(j2, 0);
  world.Step(1000);
  EXPECT_NEAR(world.data()->qpos[m->jnt_qposadr[j2]], DefaultManifest().arm_home_deg[1] * M_PI / 180, 0.02);
  const int head = mj_name2id(m, mjOBJ_GEOM, "user_face");
  const double seated_y = world.data()->geom_xpos[3 * head + 1];
  world.SetUserPresent(false);
  EXPECT_FALSE(world.user_present());
  EXPECT_GT(std::abs(world.data()->geom_xpos[3 * head + 1] - seated_y), 1.0);
}

// the message of the InputError that building with `opt` (and `manifest`) throws; "" if none
std::string BuildError(const WorldOptions& opt, const SceneManifest& manifest = DefaultManifest()) {
  try {
    World::Build(manifest, Library(), opt);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(World, BadInputGivesClearErrors) {
  WorldOptions opt;
  opt.objects = Placements({"cup_white_ceramic", "cup_white_ceramic"});
  EXPECT_NE(BuildError(opt).find("requested objects: objects[1]: object 'cup_white_ceramic' is listed twice"),
            std::string::npos);
  opt.objects = Placements({"pen_red_plastic", "teapot"});
  EXPECT_NE(BuildError(opt).find("objects[1]: unknown object 'teapot'"), std::string::npos) << BuildError(opt);
  opt.objects = {{"cup_white_ceramic", Eigen::Vector2d(5.0, 0.0), std::nullopt}};
  EXPECT_NE(BuildError(opt).find("does not lie wholly on the desk top"), std::string::npos);
  // a book whose centre is on the desk but whose edge hangs over it
  opt.objects = {{"book_red_paper", Eigen::Vector2d(0.47, 0.0), 0.0}};
  EXPECT_NE(BuildError(opt).find("does not lie wholly on the desk top"), std::string::npos);
  opt.objects = {{"book_red_paper", Eigen::Vector2d(0.0, 0.0), 0.0}, {"phone_black_metal", Eigen::Vector2d(0.05, 0.02), 0.0}};
  EXPECT_NE(BuildError(opt).find("'phone_black_metal' overlaps 'book_red_paper'"), std::string::npos) << BuildError(opt);

  // a desk too small for the default set
  SceneManifest tiny = DefaultManifest();
  tiny.desk.size_xy_m = {0.3, 0.3};
  EXPECT_NE(BuildError({}, tiny).find("too crowded"), std::string::npos) << BuildError({}, tiny);
  opt.objects.clear();
  opt.lighting = "disco";
  EXPECT_NE(BuildError(opt).find("lighting: unknown lighting preset 'disco' (valid: bright, dim)"), std::string::npos);

  // the manifest must describe the MJCF it names
  opt.lighting.clear();
  SceneManifest wrong_desk = DefaultManifest();
  wrong_desk.desk.top_z_m = 0.9;
  EXPECT_NE(BuildError(opt, wrong_desk).find("desk: does not match the MJCF's desk_top"), std::string::npos);
  SceneManifest wrong_home = DefaultManifest();
  wrong_home.arm_home_deg[2] = 200;
  EXPECT_NE(BuildError(opt, wrong_home).find("arm.home_deg[2]: outside the joint's range"), std::string::npos);
}

TEST(World, SampledLayoutsNeverStartWithObjectsTouching) {
  for (uint64_t seed = 0; seed < 20; ++seed) {
    WorldOptions opt;
    opt.seed = seed;
    opt.settle_s = 0;
    World world = World::Build(DefaultManifest(), Library(), opt);
    const mjModel* m = world.model();
    const mjData* d = world.data();
    for (int c = 0; c < d->ncon; ++c) {
      const int a = world.LabelOfGeom(d->contact[c].geom1), b = world.LabelOfGeom(d->contact[c].geom2);
      EXPECT_FALSE(a >= 6 && b >= 6) << "seed " << seed << ": " << mj_id2name(m, mjOBJ_GEOM, d->contact[c].geom1)
                                     << " touches " << mj_id2name(m, mjOBJ_GEOM, d->contact[c].geom2);
    }
  }
}

TEST(World, GripperClosesFullyAndOpensToTenCentimetres) {
  World world = World::Build(DefaultManifest(), Library());
  const mjModel* m = world.model();
  const int left = mj_name2id(m, mjOBJ_GEOM, "arm/finger_left"), right = mj_name2id(m, mjOBJ_GEOM, "arm/finger_right");
  const int joint = mj_name2id(m, mjOBJ_JOINT, "arm/finger_left");
  ASSERT_GE(left, 0);
  ASSERT_GE(right, 0);
  auto gap = [&](double q) {
    std::unique_ptr<mjData, void (*)(mjData*)> d(mj_makeData(m), mj_deleteData);
    std::memcpy(d->qpos, world.data()->qpos, sizeof(mjtNum) * m->nq);
    d->qpos[m->jnt_qposadr[joint]] = q;
    d->qpos[m->jnt_qposadr[mj_name2id(m, mjOBJ_JOINT, "arm/finger_right")]] = q;
    mj_kinematics(m, d.get());
    const Eigen::Vector3d pl(d->geom_xpos + 3 * left), pr(d->geom_xpos + 3 * right);
    return (pl - pr).norm() - m->geom_size[3 * left] - m->geom_size[3 * right];  // pads face along local x
  };
  EXPECT_NEAR(gap(0.0), 0.0, 0.001);
  EXPECT_NEAR(gap(m->jnt_range[2 * joint + 1]), 0.10, 0.001);
  // a pen (the thinnest of the paper's objects) and a cup (the widest) fit between the pads
  const double pen = Library().Get("pen_blue_plastic").size_m[1], cup = Library().Get("cup_white_ceramic").size_m[1];
  EXPECT_GT(pen, gap(0.0));
  EXPECT_LT(cup, gap(m->jnt_range[2 * joint + 1]));
}

TEST(World, MalformedOrIncompleteMjcfNamesTheProblem) {
  const auto dir = testing::TempDir();
  SceneManifest m = DefaultManifest();
  // an error after the markers keeps the line number of the scene file (line 5 here)
  testing::WriteFile(dir / "lined.xml",
                     "<mujoco>\n<asset><!-- hitf:assets --></asset>\n<worldbody><!-- hitf:objects -->\n"
                     "<geom name=\"floor\" type=\"plane\" size=\"1 1 1\"/>\n<geom type=\"box\" sizee=\"1 1 1\"/>\n"
                     "</worldbody>\n</mujoco>\n");
  m.mjcf_path = dir / "lined.xml";
  try {
    World::Build(m, Library());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 5"), std::string::npos) << e.what();
  }
  // XML syntax error: MuJoCo's message with the line
  testing::WriteFile(dir / "broken.xml", "<mujoco>\n<worldbody>\n<geom type=\"box\" size=\"1 1\n</mujoco>\n");
  m.mjcf_path = dir / "broken.xml";
  try {
    World::Build(m, Library());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("MJCF error"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("broken.xml"), std::string::npos) << e.what();
  }
  // valid MJCF without the object markers
  testing::WriteFile(dir / "nomarker.xml", "<mujoco><worldbody/></mujoco>");
  m.mjcf_path = dir / "nomarker.xml";
  EXPECT_THROW(World::Build(m, Library()), InputError);
  // markers present, but the named elements the harness needs are missing
  testing::WriteFile(dir / "bare.xml",
                     "<mujoco><asset><!-- hitf:assets --></asset><worldbody><geom name=\"floor\" type=\"plane\" "
                     "size=\"1 1 1\"/><!-- hitf:objects --></worldbody></mujoco>");
  m.mjcf_path = dir / "bare.xml";
  try {
    World::Build(m, Library());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("arm/j1_pan"), std::string::npos) << e.what();
  }
  m.mjcf_path = dir / "missing.xml";
  EXPECT_THROW(World::Build(m, Library()), InputError);
}

TEST(World, FaceAppearanceRepaintsTheTexture) {
  World world = World::Build(DefaultManifest(), Library());
  const uint64_t rev = world.face_texture_revision();
  FaceAppearance a, b;
  b.seed = 5;
  b.glasses = true;
  b.hair = "long";
  b.skin = {0.45f, 0.3f, 0.2f};
  const cv::Mat fa = PaintFace(a, 128), fb = PaintFace(b, 128);
  EXPECT_GT(cv::norm(fa, fb, cv::NORM_L1) / fa.total(), 20.0);
  EXPECT_EQ(cv::norm(fa, PaintFace(a, 128), cv::NORM_L1), 0.0) << "painting is deterministic";
  const mjModel* m = world.model();
  const int tex = mj_name2id(m, mjOBJ_TEXTURE, "user_face");
  ASSERT_GE(tex, 0);
  const size_t bytes = size_t(m->tex_width[tex]) * m->tex_height[tex] * 3;
  const std::vector<unsigned char> before(m->tex_rgb + m->tex_adr[tex], m->tex_rgb + m->tex_adr[tex] + bytes);
  world.SetFaceAppearance(b);
  EXPECT_GT(world.face_texture_revision(), rev);
  const std::vector<unsigned char> after(m->tex_rgb + m->tex_adr[tex], m->tex_rgb + m->tex_adr[tex] + bytes);
  size_t changed = 0;
  for (size_t i = 0; i < bytes; ++i) changed += before[i] != after[i];
  EXPECT_GT(changed, bytes / 4) << "the model's face texture was not repainted";
}

}  // namespace
}  // namespace hitf::sim
