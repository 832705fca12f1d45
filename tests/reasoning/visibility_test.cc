// What each ablation config may see, the paper's way, for every backend; and the baselines that
// calibrate the benchmark (oracle, random, majority).
#include <unistd.h>

#include <cctype>
#include <fstream>
#include <set>

#include <gtest/gtest.h>

#include "tests/test_files.h"

#include "reasoning/reasoning.h"

namespace hitf::reasoning {
namespace {

// library-style names and every kind of tag: what a careless caller might hand a reasoner
PlacementQuery LeakyQuery() {
  PlacementQuery q;
  q.user_id = "u1";
  const std::map<std::string, std::string> red_cup = {{"category", "cup"}, {"color", "red"}, {"shape", "cylindrical"},
                                                      {"material", "ceramic"}, {"function", "drinking"}};
  const std::map<std::string, std::string> blue_pen = {{"category", "pen"}, {"color", "blue"}, {"shape", "elongated"},
                                                       {"material", "plastic"}, {"function", "writing"}};
  q.history = {{"cup_red_ceramic", red_cup, "A"}, {"pen_blue_plastic", blue_pen, "C"}};
  q.history_summary = "cup_red_ceramic (color=red) mostly at A";
  q.current_objects = {{"cup_red_ceramic", red_cup, "A"}, {"mug red glossy", red_cup, "A"}, {"pen_blue_plastic", blue_pen, "C"},
                       {"wooden ruler", blue_pen, "C"}, {"pen_black_metal", blue_pen, "C"}};
  for (char c = 'A'; c <= 'I'; ++c) q.candidates.push_back(std::string(1, c));
  q.new_object = {"bottle_clear_glass", {{"category", "bottle"}, {"color", "clear"}, {"shape", "cylindrical"}, {"material", "glass"},
                                        {"function", "drinking"}}, ""};
  return q;
}

// the words of a text, split at anything that is not a letter
std::vector<std::string> Words(const std::string& text) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : text) {
    if (std::isalpha(static_cast<unsigned char>(c))) {
      cur += char(std::tolower(static_cast<unsigned char>(c)));
    } else if (!cur.empty()) {
      out.push_back(std::move(cur)), cur.clear();
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

// every attribute-vocabulary word in `text` (colours, shapes, materials with their synonyms)
std::vector<std::string> AttributeWordsIn(const std::string& text) {
  std::vector<std::string> found;
  for (const auto& w : Words(text)) {
    if (AttributeVocabulary::Shipped().Contains(w)) found.push_back(w);
  }
  return found;
}

std::string Strings(const PlacementQuery& q) {
  std::string all = q.user_id + " " + q.history_summary + " " + q.new_object.name;
  for (const auto& [k, v] : q.new_object.tags) all += " " + k + " " + v;
  for (const auto* list : {&q.history, &q.current_objects}) {
    for (const auto& o : *list) {
      all += " " + o.name + " " + o.location;
      for (const auto& [k, v] : o.tags) all += " " + k + " " + v;
    }
  }
  return all;
}


TEST(AttributeVocabulary, KnowsEveryShippedValueAndItsSynonyms) {
  const auto& v = AttributeVocabulary::Shipped();
  for (const char* w : {"red", "gray", "clear", "glass", "wooden", "metal", "cylindrical", "round", "Flat"}) EXPECT_TRUE(v.Contains(w)) << w;
  for (const char* w : {"cup", "pen", "glasses", "case", "2"}) EXPECT_FALSE(v.Contains(w)) << w;
  EXPECT_EQ(v.colors.at("gray"), "grey");
  EXPECT_EQ(v.materials.at("wooden"), "wood");
  EXPECT_EQ(AttributeVocabulary::Keys(), (std::vector<std::string>{"color", "shape", "material"}));
}

TEST(VisibleQuery, S1SeesClassWordsOnlyS2AddsTheAttributeHeadS3TheHistory) {
  const auto q = LeakyQuery();
  const auto s1 = VisibleQuery(q, AblationConfig::kS1);
  EXPECT_TRUE(AttributeWordsIn(Strings(s1)).empty()) << Strings(s1);
  EXPECT_TRUE(s1.history.empty());
  EXPECT_TRUE(s1.history_summary.empty());
  EXPECT_EQ(s1.new_object.name, "bottle");
  std::vector<std::string> names;
  for (const auto& o : s1.current_objects) names.push_back(o.name);
  EXPECT_EQ(names, (std::vector<std::string>{"cup", "mug glossy", "pen", "ruler", "pen 2"}));  // namesakes told apart
  // S2: colour, shape and material, and no other library metadata
  const auto s2 = VisibleQuery(q, AblationConfig::kS2);
  EXPECT_TRUE(s2.history.empty());
  for (const auto& o : s2.current_objects) {
    EXPECT_EQ(o.tags.size(), 3u) << o.name;
    EXPECT_FALSE(o.tags.count("function") || o.tags.count("category")) << o.name;
  }
  EXPECT_EQ(s2.new_object.tags, (std::map<std::string, std::string>{{"color", "clear"}, {"shape", "cylindrical"}, {"material", "glass"}}));
  const auto s3 = VisibleQuery(q, AblationConfig::kS3);
  EXPECT_EQ(s3.history.size(), 2u);
  EXPECT_FALSE(s3.history[0].tags.count("function"));
  EXPECT_EQ(s3.history_summary, q.history_summary);
}

// every backend, in S1: the prompt a text backend sends and everything a backend answers hold no
// colour, shape or material word (the embedded and baseline backends read VisibleQuery's view)
TEST(VisibleQuery, NoBackendReceivesAnAttributeWordInS1) {
  const auto q = LeakyQuery();
  std::vector<std::unique_ptr<Reasoner>> backends;
  for (const auto& name : ReasonerBackendNames()) {
    ReasonerOptions o;
    o.backend = name;
    if (name == "openai") {
      o.llm.base_url = "http://127.0.0.1:9/v1";  // nothing listens: the prompt is built and sent, then embedded decides
      o.llm.max_attempts = 1;
      o.llm.connect_timeout_s = 0.5;
      o.llm.total_budget_s = 1;
    }
    if (name == "replay") {
      o.replay_file = testing_files::ProcessTempPath("visibility_test", "empty.jsonl");
      std::ofstream(o.replay_file) << "";
    }
    if (name == "exec") {  // a policy that keeps the last query it read
      std::ofstream(testing_files::ProcessTempPath("visibility_test", "keep_query.sh")) << "read -r h\necho '{\"protocol\": \"hitf-policy\", \"version\": 1}'\n"
                                                  "while read -r q; do printf '%s\\n' \"$q\" > " << testing_files::ProcessTempPath("visibility_test", "exec_query.json").string()
                                               << "; echo '{\"location\": \"A\"}'; done\n";
      o.policy.command = "sh " + testing_files::ProcessTempPath("visibility_test", "keep_query.sh").string();
    }
    backends.push_back(MakeReasoner(o));
  }
  backends.push_back(MakeOracleReasoner([](const PlacementQuery&) { return std::optional<std::string>("B"); }));
  std::set<std::string> seen;
  for (auto& b : backends) {
    seen.insert(std::string(b->name()));
    const auto d = b->Decide(q, AblationConfig::kS1);
    ASSERT_TRUE(d.ok()) << b->name() << ": " << d.error;
    if (b->name() == "openai" || b->name() == "replay") {
      EXPECT_FALSE(d.prompt.empty()) << b->name();
      EXPECT_TRUE(AttributeWordsIn(d.prompt).empty()) << b->name() << ":\n" << d.prompt;
      EXPECT_EQ(d.prompt.find("function"), std::string::npos) << d.prompt;
    }
    auto exec_query = [] {
      std::ifstream in(testing_files::ProcessTempPath("visibility_test", "exec_query.json"));
      return std::string(std::istreambuf_iterator<char>(in), {});
    };
    if (b->name() == "exec") {
      EXPECT_FALSE(d.fallback) << d.fallback_reason;
      EXPECT_TRUE(AttributeWordsIn(exec_query()).empty()) << exec_query();
      EXPECT_EQ(exec_query().find("function"), std::string::npos) << exec_query();
    }
    const std::string said = d.next_to + " " + d.analysis + " " + d.rationale + " " + d.answer_text;
    EXPECT_TRUE(AttributeWordsIn(said).empty()) << b->name() << ": " << said;
    // S2 does see them, so the test can fail
    const auto d2 = b->Decide(q, AblationConfig::kS2);
    if (b->name() == "openai" || b->name() == "replay") {
      EXPECT_FALSE(AttributeWordsIn(d2.prompt).empty()) << d2.prompt;
    }
    if (b->name() == "exec") {
      EXPECT_FALSE(AttributeWordsIn(exec_query()).empty()) << exec_query();
    }
  }
  for (const char* n : {"embedded", "openai", "replay", "exec", "random", "majority", "oracle"}) EXPECT_TRUE(seen.count(n)) << n;
}

TEST(Baselines, OracleAnswersTheGroundTruthNextToAnObjectThere) {
  // the ground truth is the caller's (it sees the query as given, before VisibleQuery)
  auto oracle = MakeOracleReasoner([](const PlacementQuery& q) {
    return q.new_object.name == "bottle_clear_glass" ? std::optional<std::string>("C") : std::nullopt;
  });
  EXPECT_EQ(oracle->name(), "oracle");
  const auto d = oracle->Decide(LeakyQuery(), AblationConfig::kS1);
  ASSERT_TRUE(d.ok()) << d.error;
  EXPECT_EQ(d.location, "C");
  EXPECT_EQ(d.next_to, "pen");  // the first object the config sees at C
  auto q = LeakyQuery();
  q.new_object.name = "stapler";
  EXPECT_FALSE(oracle->Decide(q, AblationConfig::kS1).ok());  // no ground truth: a failure value, not a guess
}

TEST(Baselines, RandomIsUniformOverTheCandidatesAndSeeded) {
  auto a = MakeRandomReasoner(7), b = MakeRandomReasoner(7);
  std::map<std::string, int> counts;
  const auto q = LeakyQuery();
  constexpr int kDraws = 9000;
  for (int i = 0; i < kDraws; ++i) {
    const auto da = a->Decide(q, AblationConfig::kS2), db = b->Decide(q, AblationConfig::kS2);
    ASSERT_EQ(da.location, db.location);
    ++counts[da.location];
  }
  EXPECT_EQ(counts.size(), 9u);
  for (const auto& [l, n] : counts) EXPECT_NEAR(n, kDraws / 9.0, 4 * std::sqrt(kDraws / 9.0)) << l;
}

TEST(Baselines, MajorityTakesTheFullestLocation) {
  auto m = MakeMajorityReasoner();
  const auto d = m->Decide(LeakyQuery(), AblationConfig::kS1);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d.location, "C");  // three objects at C, two at A
  EXPECT_EQ(BaselineNames(), (std::vector<std::string>{"oracle", "random", "majority"}));
}

}  // namespace
}  // namespace hitf::reasoning
