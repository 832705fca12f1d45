#include <fstream>

#include <gtest/gtest.h>

#include "reasoning/reasoning.h"

namespace hitf::reasoning {
namespace {

const std::vector<ObjectView> kDesk = {{"mug_green_ceramic", {{"color", "green"}, {"material", "ceramic"}}, "B"},
                                       {"pen_blue_plastic", {{"color", "blue"}, {"material", "plastic"}}, "A"}};
const ObjectView kNew = {"cup_white_ceramic", {{"color", "white"}, {"material", "ceramic"}}, ""};
const std::string kHistory = "- mug_green_ceramic: usually in region B (5 of 5 sightings)";

TEST(Prompt, EachConfigSeesOnlyItsEvidence) {
  const PromptTemplate t = PromptTemplate::LoadDefault();
  const std::string s1 = t.Build(AblationConfig::kS1, kHistory, kDesk, kNew);
  const std::string s2 = t.Build(AblationConfig::kS2, kHistory, kDesk, kNew);
  const std::string s3 = t.Build(AblationConfig::kS3, kHistory, kDesk, kNew);
  for (const std::string* p : {&s1, &s2, &s3}) {
    EXPECT_NE(p->find("You are an assistant that analyzes users' desktop organization habits."), std::string::npos);
    EXPECT_NE(p->find("- mug_green_ceramic at B"), std::string::npos) << *p;
    EXPECT_NE(p->find("- name: cup_white_ceramic"), std::string::npos);
    EXPECT_NE(p->find("2. Recommendation: place next to <OBJECT_NAME>"), std::string::npos);
    EXPECT_EQ(p->find("{"), std::string::npos) << "every placeholder is filled";
  }
  // S1: names and positions only
  EXPECT_EQ(s1.find("ceramic)"), std::string::npos);
  EXPECT_EQ(s1.find("material="), std::string::npos);
  EXPECT_EQ(s1.find("usually in region"), std::string::npos);
  // S2: + tags
  EXPECT_NE(s2.find("(tags: color=green, material=ceramic)"), std::string::npos) << s2;
  EXPECT_NE(s2.find("- tags: color=white, material=ceramic"), std::string::npos);
  EXPECT_EQ(s2.find("usually in region"), std::string::npos);
  // S3: + history
  EXPECT_NE(s3.find("usually in region B"), std::string::npos);
  EXPECT_NE(s3.find("(tags: color=green"), std::string::npos);
}

TEST(Prompt, ValuesAreNotExpandedAndTemplatesAreChecked) {
  const PromptTemplate t = PromptTemplate::LoadDefault();
  ObjectView odd = kNew;
  odd.name = "{history_summary}";
  const std::string p = t.Build(AblationConfig::kS3, kHistory, kDesk, odd);
  EXPECT_NE(p.find("- name: {history_summary}"), std::string::npos) << "a value is inserted verbatim";
  EXPECT_EQ(p.find("- name: - mug_green_ceramic: usually"), std::string::npos);

  const auto path = std::filesystem::temp_directory_path() / "hitf_prompt_bad.txt";
  std::ofstream(path) << "no placeholders here {history_summary}";
  try {
    PromptTemplate::Load(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("{current_objects_summary}: placeholder missing"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
  EXPECT_THROW(PromptTemplate::Load("/nonexistent/prompt.txt"), InputError);
  EXPECT_EQ(ParseAblationConfig("s3"), AblationConfig::kS3);
  EXPECT_THROW(ParseAblationConfig("S4"), InputError);
}

}  // namespace
}  // namespace hitf::reasoning
