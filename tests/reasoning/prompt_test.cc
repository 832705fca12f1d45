#include <fstream>

#include <gtest/gtest.h>

#include "reasoning/reasoning.h"

namespace hitf::reasoning {
namespace {

const std::vector<ObjectView> kDeskViews = {{"mug_green_ceramic", {{"color", "green"}, {"material", "ceramic"}}, "B"},
                                       {"pen_blue_plastic", {{"color", "blue"}, {"material", "plastic"}}, "A"}};
const ObjectView kNew = {"cup_white_ceramic", {{"color", "white"}, {"material", "ceramic"}}, ""};
const std::string kHistory = "- mug_green_ceramic: usually in region B (5 of 5 sightings)";

TEST(Prompt, EachConfigSeesOnlyItsEvidence) {
  const PromptTemplate t = PromptTemplate::LoadDefault();
  const std::string s1 = t.Build(AblationConfig::kS1, kHistory, kDeskViews, kNew);
  const std::string s2 = t.Build(AblationConfig::kS2, kHistory, kDeskViews, kNew);
  const std::string s3 = t.Build(AblationConfig::kS3, kHistory, kDeskViews, kNew);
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

TEST(Prompt, TheDefaultIsThePapersAppendixBAndTheStrictOneAddsAnInstruction) {
  const std::string paper = PromptTemplate::LoadDefault().text();
  EXPECT_NE(paper.find("- name: {new_object['name']}\n- tags: {new_object['tags']}"), std::string::npos);
  EXPECT_NE(paper.find("1. Analysis: <summarize the user's organization logic>"), std::string::npos);
  EXPECT_NE(paper.find("3. Rationale: <one sentence explaining the reason>"), std::string::npos);
  EXPECT_EQ(paper.find("must be the name"), std::string::npos) << "the paper's prompt has no extra instruction";
  const PromptTemplate strict = PromptTemplate::LoadStrict();
  EXPECT_NE(strict.text().find("<OBJECT_NAME> must be the name of one of the items currently on the desk"), std::string::npos);
  const std::string built = strict.Build(AblationConfig::kS2, kHistory, kDeskViews, kNew);
  EXPECT_NE(built.find("- name: cup_white_ceramic\n- tags: color=white, material=ceramic"), std::string::npos) << built;
  // a template in the older spelling of the new object's placeholders still works
  const auto path = std::filesystem::temp_directory_path() / "hitf_prompt_old.txt";
  std::ofstream(path) << "{history_summary} {current_objects_summary} {new_object_name} {new_object_tags}";
  EXPECT_EQ(PromptTemplate::Load(path).Build(AblationConfig::kS1, "", {}, kNew),
            "(no history available) (the desk is empty) cup_white_ceramic (not available)");
  std::filesystem::remove(path);
}

TEST(Prompt, ValuesAreNotExpandedAndTemplatesAreChecked) {
  const PromptTemplate t = PromptTemplate::LoadDefault();
  ObjectView odd = kNew;
  odd.name = "{history_summary}";
  const std::string p = t.Build(AblationConfig::kS3, kHistory, kDeskViews, odd);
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

namespace hitf::reasoning {
namespace {

// the one history summary: per object (by name and the tags kept), its usual place and counts;
// the prompt's text is made from it, so a query and its JSON form (what `hitf place` reads) give
// the same prompt
TEST(HistorySummary, OneSummaryPerObjectMakesThePromptText) {
  PlacementQuery q;
  q.history = {{"mug", {{"color", "red"}}, "A"}, {"mug", {{"color", "red"}}, "C"}, {"mug", {{"color", "red"}}, "A"},
               {"mug", {{"color", "blue"}}, "E"}, {"pen", {{"color", "red"}, {"category", "writing"}}, "B"},
               {"mug", {{"color", "red"}}, "C"}};
  const auto all = SummarizeHistory(q.history);
  ASSERT_EQ(all.size(), 3u);  // the red mug, the blue mug, the pen
  EXPECT_EQ(all[0].object.name, "mug");
  EXPECT_EQ(all[0].sightings, 4);
  EXPECT_EQ(all[0].modal_count, 2);
  EXPECT_EQ(all[0].object.location, "C") << "a tie goes to the location seen latest";
  EXPECT_EQ(all[0].last_index, 5u);
  EXPECT_EQ(all[1].object.location, "E");
  EXPECT_EQ(all[2].object.tags.count("category"), 1u);
  // with a tag filter, the filtered keys neither split objects nor appear
  const auto visible = SummarizeHistory(q.history, IsVisibleTag);
  ASSERT_EQ(visible.size(), 3u);
  EXPECT_EQ(visible[2].object.tags.count("category"), 0u);

  const std::string text = HistorySummaryText(q.history);
  EXPECT_EQ(text.find("- mug (color=red): usually at C (2 of 4 times)"), 0u) << text;  // latest first
  EXPECT_NE(text.find("- mug (color=blue): usually at E (1 of 1 times)"), std::string::npos) << text;
  EXPECT_EQ(HistorySummaryText(q.history, {1, 2000}).find("(2 more objects omitted)"), text.find('\n') + 1);

  q.current_objects = {{"mug", {{"color", "red"}}, "C"}};
  q.new_object = {"cup", {{"color", "red"}}, ""};
  const PromptTemplate t = PromptTemplate::LoadDefault();
  const PlacementQuery visible_query = VisibleQuery(q, AblationConfig::kS3);
  const PlacementQuery from_json = VisibleQuery(PlacementQueryFromJson(PlacementQueryToJson(q), "q.json"), AblationConfig::kS3);
  EXPECT_EQ(BuildPrompt(t, visible_query, AblationConfig::kS3), BuildPrompt(t, from_json, AblationConfig::kS3));
  EXPECT_NE(BuildPrompt(t, visible_query, AblationConfig::kS3).find("usually at C (2 of 4 times)"), std::string::npos);
}

}  // namespace
}  // namespace hitf::reasoning
