#include "tests/sim/sim_fixture.h"

namespace hitf::sim {
namespace {

using testing::DefaultManifest;

TEST(SceneManifest, RegionGridCoversTheDeskInLetterOrder) {
  const Desk& desk = DefaultManifest().desk;
  const auto coords = desk.LetterToCoord();
  ASSERT_EQ(coords.size(), 9u);
  std::string letters;
  for (const auto& [l, c] : coords) letters += l;
  EXPECT_EQ(letters, "ABCDEFGHI");
  // A is on the user's side (y max) at x min; I on the robot's side at x max
  EXPECT_LT(coords.at('A').x(), coords.at('C').x());
  EXPECT_GT(coords.at('A').y(), coords.at('G').y());
  EXPECT_NEAR(coords.at('E').x(), desk.center_xy_m.x(), 1e-12);
  EXPECT_NEAR(coords.at('E').y(), desk.center_xy_m.y(), 1e-12);
  for (const auto& [l, c] : coords) {
    EXPECT_EQ(desk.RegionAt(c.x(), c.y()), l);
    EXPECT_DOUBLE_EQ(c.z(), desk.top_z_m);
  }
  // cells tile the desk: their areas sum to the desk's
  double area = 0;
  for (const auto& r : desk.regions) area += (r.max_xy_m - r.min_xy_m).prod();
  EXPECT_NEAR(area, desk.size_xy_m.prod(), 1e-12);
  EXPECT_FALSE(desk.RegionAt(desk.center_xy_m.x() + desk.size_xy_m.x(), 0).has_value());
}

TEST(SceneManifest, ResolveRejectsUnknownNamesAndListsShippedScenes) {
  try {
    SceneManifest::Resolve("no_such_scene");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("desk_default"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SceneManifest::Resolve("/nonexistent/scene.json"), InputError);
  const auto names = SceneManifest::ShippedSceneNames();
  EXPECT_NE(std::find(names.begin(), names.end(), "desk_default"), names.end());
}

TEST(SceneManifest, RejectsUnknownKeysAndBadLighting) {
  auto json = ReadJsonFile(DefaultManifest().manifest_path);
  const auto dir = testing::TempDir();
  auto with_extra = json;
  with_extra["desk"]["colour"] = "red";
  testing::WriteFile(dir / "a.json", with_extra.dump());
  try {
    SceneManifest::FromJsonFile(dir / "a.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("desk.colour: unknown key"), std::string::npos) << e.what();
  }
  auto bad_default = json;
  bad_default["lighting"]["default"] = "disco";
  testing::WriteFile(dir / "b.json", bad_default.dump());
  EXPECT_THROW(SceneManifest::FromJsonFile(dir / "b.json"), InputError);
}

}  // namespace
}  // namespace hitf::sim
