#include <set>

#include "tests/sim/sim_fixture.h"

namespace hitf::sim {
namespace {

using testing::Library;

TEST(ObjectLibrary, HasAtLeastAHundredObjectsWithCompleteMetadata) {
  const ObjectLibrary& lib = Library();
  ASSERT_GE(lib.objects().size(), 100u);
  for (const auto& o : lib.objects()) {
    SCOPED_TRACE(o.name);
    for (const auto& [key, value] : o.Attributes()) EXPECT_FALSE(value.empty()) << key;
    EXPECT_TRUE(lib.colors().count(o.color));
    EXPECT_TRUE(lib.colors().count(o.accent_color));
    EXPECT_TRUE(lib.materials().count(o.material));
    EXPECT_GE(o.mass_kg, 0.005);
    EXPECT_LE(o.mass_kg, 1.5);
    for (double s : o.size_m) EXPECT_GT(s, 0.001);
    EXPECT_LT(o.FootprintRadius(), 0.25);
    EXPECT_FALSE(o.parts.empty());
    for (const auto& p : o.parts) {
      EXPECT_TRUE(lib.colors().count(p.color)) << p.color;
      EXPECT_TRUE(lib.materials().count(p.material)) << p.material;
    }
  }
}

TEST(ObjectLibrary, PaperCategoriesHaveFourDistinctInstancesAndTwentyFiveCategoriesExist) {
  std::map<std::string, std::vector<const ObjectInfo*>> by_category;
  for (const auto& o : Library().objects()) by_category[o.category].push_back(&o);
  for (const char* cat : {"cup", "pen", "perfume", "watch"}) {
    SCOPED_TRACE(cat);
    const auto& inst = by_category[cat];
    ASSERT_GE(inst.size(), 4u);
    std::set<std::map<std::string, std::string>> distinct;
    for (const auto* o : inst) distinct.insert(o->Attributes());
    EXPECT_EQ(distinct.size(), inst.size()) << "instances must differ in at least one attribute";
  }
  EXPECT_GE(by_category.size(), 25u);
}

// every colour and material of the vocabularies, and every shape (the six below and any other an
// object carries), is on at least five objects, so a user who sorts by one value has a group to sort
TEST(ObjectLibrary, EveryColourShapeAndMaterialValueIsOnFiveObjects) {
  const ObjectLibrary& lib = Library();
  std::map<std::string, int> colors, materials, shapes;
  for (const auto& c : lib.colors()) colors[c.first] = 0;
  for (const auto& m : lib.materials()) materials[m.first] = 0;
  for (const char* s : {"rectangular", "cylindrical", "elongated", "flat", "irregular", "round"}) shapes[s] = 0;
  for (const auto& o : lib.objects()) {
    ++colors[o.color];
    ++materials[o.material];
    ++shapes[o.shape];
  }
  auto expect_five = [](const char* kind, const std::map<std::string, int>& counts) {
    for (const auto& [value, n] : counts) EXPECT_GE(n, 5) << kind << " '" << value << "' is on only " << n << " objects";
  };
  expect_five("colour", colors);
  expect_five("material", materials);
  expect_five("shape", shapes);
}

TEST(ObjectLibrary, MaterialsRenderDifferently) {
  const auto& m = Library().materials();
  ASSERT_TRUE(m.count("glass") && m.count("metal") && m.count("paper"));
  EXPECT_LT(m.at("glass").alpha, 1.0f);
  EXPECT_GT(m.at("metal").reflectance, m.at("paper").reflectance);
  EXPECT_GT(m.at("metal").shininess, m.at("paper").shininess);
}

TEST(ObjectLibrary, GetUnknownNameSuggestsCloseNames) {
  try {
    Library().Get("cup_white_ceramik");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cup_white_ceramic"), std::string::npos) << e.what();
  }
  EXPECT_EQ(Library().Find("no_such_object"), nullptr);
}

class BadLibrary : public ::testing::Test {
 protected:
  // a copy of the shipped vocabularies with a library written by the test
  std::string LoadError(const std::string& library_json) {
    const auto dir = testing::TempDir();
    testing::WriteFile(dir / "library.json", library_json);
    try {
      ObjectLibrary::Load(dir / "library.json", DataRoot() / "assets" / "vocab");
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
};

TEST_F(BadLibrary, NamesFileFieldAndReason) {
  const std::string cat = R"("categories": {"cup": {"shape": "c", "function": "d", "accent": "white",
      "parts": [{"type": "box", "size": [0.1, 0.1, 0.1], "pos": [0, 0, 0.1]}]}})";
  EXPECT_NE(LoadError("{" + cat + R"(, "objects": [{"name": "a", "category": "cup", "color": "mauve", "material": "glass", "mass_kg": 0.1}]})")
                .find("objects[0].color: unknown colour 'mauve'"),
            std::string::npos);
  EXPECT_NE(LoadError("{" + cat + R"(, "objects": [{"name": "a", "category": "bowl", "color": "red", "material": "glass", "mass_kg": 0.1}]})")
                .find("objects[0].category: unknown category 'bowl'"),
            std::string::npos);
  EXPECT_NE(LoadError("{" + cat + R"(, "objects": [{"name": "a", "category": "cup", "color": "red", "material": "glass", "mass_kg": 0.1, "colour": "x"}]})")
                .find("objects[0].colour: unknown key"),
            std::string::npos);
  EXPECT_NE(LoadError("{" + cat + R"(, "objects": [{"name": "a", "category": "cup", "color": "red", "material": "glass"}]})")
                .find("objects[0].mass_kg: missing required field"),
            std::string::npos);
  EXPECT_NE(LoadError(R"({"categories": {}, "objects": [)").find("malformed JSON at line 1"), std::string::npos);
  const std::string below = R"({"categories": {"cup": {"shape": "c", "function": "d", "accent": "white",
      "parts": [{"type": "sphere", "size": [0.1], "pos": [0, 0, 0.05]}]}}, "objects": [{"name": "a", "category": "cup", "color": "red", "material": "glass", "mass_kg": 0.1}]})";
  EXPECT_NE(LoadError(below).find("below the desk surface"), std::string::npos);
  // a part too small for MuJoCo's contacts and the renderer (its object would vanish), or far away
  const std::string tiny = R"({"categories": {"cup": {"shape": "c", "function": "d", "accent": "white",
      "parts": [{"type": "sphere", "size": [1e-300], "pos": [0, 0, 0.05]}]}}, "objects": [{"name": "a", "category": "cup", "color": "red", "material": "glass", "mass_kg": 0.1}]})";
  EXPECT_NE(LoadError(tiny).find("categories.cup.parts[0].size: sizes (half-extents and radii) must lie in [0.0001, 1] metres"), std::string::npos)
      << LoadError(tiny);
  const std::string far = R"({"categories": {"cup": {"shape": "c", "function": "d", "accent": "white",
      "parts": [{"type": "sphere", "size": [0.01], "pos": [0, 0, 1e9]}]}}, "objects": [{"name": "a", "category": "cup", "color": "red", "material": "glass", "mass_kg": 0.1}]})";
  EXPECT_NE(LoadError(far).find("pos: each coordinate must lie in [-1, 1] metres"), std::string::npos) << LoadError(far);
}

}  // namespace
}  // namespace hitf::sim
