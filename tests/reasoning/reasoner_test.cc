// The Reasoner interface: the ablation view, the query format, anchors, the contract every
// backend meets, the embedded reasoner's behaviour, and the text backends' fallback policy.
#include <cstdlib>
#include <fstream>

#include <gtest/gtest.h>

#include "tests/test_files.h"

#include "reasoning/reasoning.h"
#include "tests/reasoning/fake_llm_server.h"

namespace hitf::reasoning {
namespace {

// a colour-grouped desk: red things at A, blue things at C; the new object is red
PlacementQuery ColorQuery() {
  PlacementQuery q;
  q.user_id = "u1";
  q.history = {{"book", {{"color", "red"}}, "A"}, {"stapler", {{"color", "red"}}, "A"},
               {"notebook", {{"color", "blue"}}, "C"}, {"bottle", {{"color", "blue"}}, "C"}};
  q.current_objects = {{"mug", {{"color", "red"}}, "A"}, {"ruler", {{"color", "blue"}}, "C"}};
  q.new_object = {"scissors", {{"color", "red"}}, ""};
  return q;
}


TEST(VisibleQuery, EachConfigSeesOnlyItsEvidence) {
  const auto q = ColorQuery();
  const auto s1 = VisibleQuery(q, AblationConfig::kS1);
  EXPECT_TRUE(s1.history.empty());
  for (const auto& o : s1.current_objects) EXPECT_TRUE(o.tags.empty()) << o.name;
  EXPECT_TRUE(s1.new_object.tags.empty());
  EXPECT_EQ(s1.current_objects.size(), 2u);
  const auto s2 = VisibleQuery(q, AblationConfig::kS2);
  EXPECT_TRUE(s2.history.empty());
  EXPECT_EQ(s2.current_objects[0].tags.at("color"), "red");
  EXPECT_EQ(s2.new_object.tags.at("color"), "red");
  const auto s3 = VisibleQuery(q, AblationConfig::kS3);
  EXPECT_EQ(s3.history.size(), 4u);
}

TEST(PlacementQueryJson, ReadsTheDocumentedFormatAndRoundTrips) {
  const auto j = nlohmann::json::parse(R"({"user_id": "u1",
     "history": [{"object": "banana", "tags": {"color": "yellow"}, "location": "coffee table"}],
     "current_objects": [{"name": "mug", "location": "B"}],
     "candidates": ["coffee table", "storage box"],
     "query": {"name": "orange", "tags": {"color": "orange"}}})");
  const auto q = PlacementQueryFromJson(j, "q.json");
  EXPECT_EQ(q.user_id, "u1");
  ASSERT_EQ(q.history.size(), 1u);
  EXPECT_EQ(q.history[0].location, "coffee table");
  EXPECT_EQ(q.history[0].tags.at("color"), "yellow");
  EXPECT_EQ(q.current_objects[0].location, "B");
  EXPECT_EQ(q.candidates.size(), 2u);
  EXPECT_EQ(q.new_object.name, "orange");
  const auto again = PlacementQueryFromJson(PlacementQueryToJson(q), "again");
  EXPECT_EQ(PlacementQueryToJson(again), PlacementQueryToJson(q));
}

TEST(PlacementQueryJson, BadQueriesNameTheFileAndField) {
  auto error_of = [](const std::string& text) {
    try {
      PlacementQueryFromJson(nlohmann::json::parse(text), "in.jsonl:7");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error_of(R"({"history": []})").find("in.jsonl:7: query"), std::string::npos);
  EXPECT_NE(error_of(R"({"query": {"tags": {}}})").find("query.name"), std::string::npos);
  EXPECT_NE(error_of(R"({"query": {"name": "x"}, "histroy": []})").find("histroy"), std::string::npos);
  EXPECT_NE(error_of(R"({"query": {"name": "x"}, "history": [{"object": "a", "location": "A"}, {"object": "b"}]})")
                .find("history[1].location"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"query": {"name": "x", "tags": {"color": 3}}})").find("query.tags.color"), std::string::npos);
  EXPECT_NE(error_of(R"({"query": {"name": "x"}, "candidates": ["A", ""]})").find("candidates[1]"), std::string::npos);
  EXPECT_NE(error_of(R"([1, 2])").find("in.jsonl:7"), std::string::npos);
}

TEST(Anchors, AreTheDeskElseTheHistoryAtItsMostFrequentLocation) {
  PlacementQuery q;
  q.history = {{"pen", {}, "A"}, {"pen", {}, "B"}, {"pen", {}, "B"}, {"cup", {}, "C"}, {"cup", {}, "D"}};
  auto anchors = Anchors(q);
  ASSERT_EQ(anchors.size(), 2u);
  EXPECT_EQ(anchors[0].name, "pen");
  EXPECT_EQ(anchors[0].location, "B");
  EXPECT_EQ(anchors[1].location, "D");  // a tie goes to the latest
  q.current_objects = {{"mug", {}, "E"}};
  anchors = Anchors(q);
  ASSERT_EQ(anchors.size(), 1u);
  EXPECT_EQ(anchors[0].name, "mug");
}

TEST(ReasonerFactory, ListsTheBackendsAndRefusesUnknownOnes) {
  EXPECT_EQ(ReasonerBackendNames(), (std::vector<std::string>{"embedded", "openai", "replay", "exec", "random", "majority"}));
  ReasonerOptions o;
  o.backend = "gpt5";
  try {
    MakeReasoner(o);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("embedded, openai, replay, exec, random, majority"), std::string::npos) << e.what();
  }
  // the oracle needs ground truth, which only the harness has: a clear refusal, not an unknown name
  o.backend = "oracle";
  try {
    MakeReasoner(o);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("hidden rules"), std::string::npos) << e.what();
  }
  o.backend = "replay";
  o.replay_file = testing_files::ProcessTempPath("reasoner_test", "missing.jsonl");
  EXPECT_THROW(MakeReasoner(o), InputError);
}

TEST(ReasonerOptions, RejectUnknownKeysAndNeverHoldAKey) {
  EXPECT_THROW(ReasonerOptions::FromJson(nlohmann::json::parse(R"({"backend": "openai", "api_key": "x"})"), "c.json"), InputError);
  EXPECT_THROW(ReasonerOptions::FromJson(nlohmann::json::parse(R"({"llm": {"modle": "x"}})"), "c.json"), InputError);
  EXPECT_THROW(ReasonerOptions::FromJson(nlohmann::json::parse(R"({"cache_mode": "sometimes"})"), "c.json"), InputError);
  auto error_of = [](const char* text) {
    try {
      ReasonerOptions::FromJson(nlohmann::json::parse(text), "c.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error_of(R"({"backend": "opneai"})").find("c.json: backend: unknown reasoner backend 'opneai'"), std::string::npos);
  EXPECT_NE(error_of(R"({"llm": {"connect_timeout_s": 0}})").find("llm.connect_timeout_s"), std::string::npos);
  EXPECT_NE(error_of(R"({"llm": {"backoff_max_s": -1}})").find("llm.backoff_max_s"), std::string::npos);
  EXPECT_NE(error_of(R"({"llm": {"max_response_bytes": -5}})").find("llm.max_response_bytes"), std::string::npos);
  EXPECT_NE(error_of(R"({"llm": {"max_tokens": 4294967297}})").find("llm.max_tokens"), std::string::npos);
  const auto o = ReasonerOptions::FromJson(
      nlohmann::json::parse(R"({"backend": "openai", "llm": {"model": "llama3", "base_url": "http://localhost:8080/v1"}, "cache_mode": "read"})"),
      "c.json");
  EXPECT_EQ(o.llm.model, "llama3");
  EXPECT_EQ(o.cache_mode, memory::CacheMode::kRead);
  EXPECT_EQ(ReasonerOptions::FromJson(o.ToJson(), "again").ToJson(), o.ToJson());
}

TEST(EmbeddedReasoner, FollowsTheAttributeThatGroupsTheDeskAndSaysSo) {
  auto r = MakeReasoner({});
  const auto d = r->Decide(ColorQuery(), AblationConfig::kS3);
  ASSERT_TRUE(d.ok()) << d.error;
  EXPECT_EQ(d.backend, "embedded");
  EXPECT_EQ(d.location, "A");
  EXPECT_EQ(d.next_to, "mug");  // an anchor on the desk at A
  EXPECT_NE(d.rationale.find("color"), std::string::npos) << d.rationale;
  EXPECT_FALSE(d.fallback);
  // the answer text meets the three-line contract
  const auto parsed = ParseAnswer(d.answer_text, {"mug", "ruler"});
  ASSERT_TRUE(parsed.ok()) << d.answer_text;
  EXPECT_EQ(parsed.answer->next_to, "mug");
}

TEST(EmbeddedReasoner, IsDeterministicAcrossInstances) {
  auto a = MakeReasoner({}), b = MakeReasoner({});
  const auto q = ColorQuery();
  const auto da = a->Decide(q, AblationConfig::kS3), db = b->Decide(q, AblationConfig::kS3), da2 = a->Decide(q, AblationConfig::kS3);
  EXPECT_EQ(da.answer_text, db.answer_text);
  EXPECT_EQ(da.answer_text, da2.answer_text);
}

TEST(EmbeddedReasoner, SeesNoTagsInS1AndNoHistoryBeforeS3) {
  auto r = MakeReasoner({});
  auto q = ColorQuery();
  // S1: names only; colour is invisible, so it cannot be the reason
  const auto s1 = r->Decide(q, AblationConfig::kS1);
  ASSERT_TRUE(s1.ok()) << s1.error;
  EXPECT_EQ(s1.rationale.find("color"), std::string::npos) << s1.rationale;
  EXPECT_NE(s1.analysis.find("2 placed objects"), std::string::npos) << s1.analysis;  // the desk only
  // with nothing on the desk, S1 and S2 have no evidence at all; S3 has the history
  q.current_objects.clear();
  EXPECT_FALSE(r->Decide(q, AblationConfig::kS2).ok());
  EXPECT_NE(r->Decide(q, AblationConfig::kS1).error.find("no evidence"), std::string::npos);
  const auto s3 = r->Decide(q, AblationConfig::kS3);
  ASSERT_TRUE(s3.ok()) << s3.error;
  EXPECT_EQ(s3.location, "A");
  EXPECT_TRUE(s3.next_to == "book" || s3.next_to == "stapler") << s3.next_to;
}

TEST(EmbeddedReasoner, AnswersOnlyWithACandidateAndUsesWordNetForNames) {
  auto r = MakeReasoner({});
  PlacementQuery q;
  q.history = {{"pen", {}, "pen cup"}, {"pencil", {}, "pen cup"}, {"apple", {}, "fruit bowl"}, {"banana", {}, "fruit bowl"}};
  q.new_object = {"orange", {}, ""};
  auto d = r->Decide(q, AblationConfig::kS3);
  EXPECT_EQ(d.location, "fruit bowl") << d.rationale;
  q.new_object = {"crayon", {}, ""};
  d = r->Decide(q, AblationConfig::kS3);
  EXPECT_EQ(d.location, "pen cup") << d.rationale;
  q.candidates = {"pen cup", "drawer"};
  d = r->Decide(q, AblationConfig::kS3);
  EXPECT_EQ(d.location, "pen cup");
  q.candidates = {"fruit bowl", "drawer"};
  d = r->Decide(q, AblationConfig::kS3);
  EXPECT_EQ(d.location, "drawer") << d.rationale;  // the evidence speaks against the fruit bowl
  EXPECT_EQ(d.next_to, "");
  q.candidates = {"drawer", "shelf"};
  d = r->Decide(q, AblationConfig::kS3);
  EXPECT_FALSE(d.ok());  // nothing is known about either candidate
  EXPECT_NE(d.error.find("candidate"), std::string::npos) << d.error;
}

TEST(EmbeddedReasoner, TheHistoryOutranksTheDeskForObjectsItKnows) {
  auto r = MakeReasoner({});
  PlacementQuery q;
  // this user keeps drinkware at A and writing things at C; someone else left the desk otherwise
  q.history = {{"mug", {}, "A"}, {"teacup", {}, "A"}, {"pen", {}, "C"}, {"pencil", {}, "C"}};
  q.current_objects = {{"mug", {}, "E"}, {"teacup", {}, "E"}, {"pen", {}, "G"}, {"pencil", {}, "G"}};
  q.new_object = {"coffee cup", {}, ""};
  const auto s3 = r->Decide(q, AblationConfig::kS3);
  EXPECT_EQ(s3.location, "A") << s3.rationale;
  // without the history only the desk is evidence
  EXPECT_EQ(r->Decide(q, AblationConfig::kS2).location, "E");
}

TEST(EmbeddedReasoner, AnObjectSeenBeforeGoesWhereItWas) {
  auto r = MakeReasoner({});
  PlacementQuery q;
  q.history = {{"pen", {}, "A"}, {"pencil", {}, "A"}, {"stapler", {}, "I"}, {"marker", {}, "A"}};
  q.new_object = {"stapler", {}, ""};
  EXPECT_EQ(r->Decide(q, AblationConfig::kS3).location, "I");
}

// every backend on the same query: a decision whose location and neighbour are consistent
TEST(ReasonerContract, EveryBackendDecidesConsistently) {
  const auto q = ColorQuery();
  auto embedded = MakeReasoner({});
  const auto reference = embedded->Decide(q, AblationConfig::kS2);
  ASSERT_TRUE(reference.ok());
  const std::string prompt = BuildPrompt(PromptTemplate::LoadDefault(), VisibleQuery(q, AblationConfig::kS2), AblationConfig::kS2);

  const auto replay_file = testing_files::ProcessTempPath("reasoner_test", "contract_replay.jsonl");
  std::ofstream(replay_file) << ReplayLine(prompt, reference.answer_text) << "\n";
  FakeLlmServer server([&](int, const httplib::Request&, httplib::Response& res) {
    res.set_content(Completion(reference.answer_text), "application/json");
  });

  for (const auto& name : ReasonerBackendNames()) {
    ReasonerOptions o;
    o.backend = name;
    o.replay_file = replay_file;
    o.llm = FastConfig(server.url());
    // exec: a policy that answers what the reference decided
    std::ofstream(testing_files::ProcessTempPath("reasoner_test", "contract_policy.sh")) << "read -r h\necho '{\"protocol\": \"hitf-policy\", \"version\": 1}'\n"
                                                     "while read -r q; do echo '"
                                                  << nlohmann::json{{"location", reference.location}, {"next_to", reference.next_to}}.dump()
                                                  << "'; done\n";
    o.policy.command = "sh " + testing_files::ProcessTempPath("reasoner_test", "contract_policy.sh").string();
    auto r = MakeReasoner(o);
    EXPECT_EQ(r->name(), name);
    const auto d = r->Decide(q, AblationConfig::kS2);
    ASSERT_TRUE(d.ok()) << name << ": " << d.error;
    EXPECT_FALSE(d.fallback) << name << ": " << d.fallback_reason;
    EXPECT_EQ(d.backend, name);
    EXPECT_EQ(d.location, reference.location) << name;
    EXPECT_EQ(d.next_to, reference.next_to) << name;
    EXPECT_GE(d.latency_ms, 0) << name;
    const auto anchors = Anchors(q);
    EXPECT_TRUE(std::any_of(anchors.begin(), anchors.end(), [&](const ObjectView& a) { return a.name == d.next_to && a.location == d.location; }))
        << name;
  }
}

TEST(TextBackends, FailuresFallBackToEmbeddedAndAreRecorded) {
  const auto q = ColorQuery();
  const auto replay_file = testing_files::ProcessTempPath("reasoner_test", "fallback_replay.jsonl");
  const std::string prompt = BuildPrompt(PromptTemplate::LoadDefault(), VisibleQuery(q, AblationConfig::kS3), AblationConfig::kS3);
  std::ofstream(replay_file) << ReplayLine("some other prompt", "1. Analysis: x\n2. Recommendation: place next to mug\n3. Rationale: y") << "\n";
  ReasonerOptions o;
  o.backend = "replay";
  o.replay_file = replay_file;
  auto d = MakeReasoner(o)->Decide(q, AblationConfig::kS3);
  ASSERT_TRUE(d.ok());
  EXPECT_TRUE(d.fallback);
  EXPECT_EQ(d.backend, "embedded");
  EXPECT_NE(d.fallback_reason.find("replay: no recorded answer"), std::string::npos) << d.fallback_reason;
  EXPECT_EQ(d.prompt, prompt);

  // an answer naming something that is not on the desk
  std::ofstream(replay_file) << ReplayLine(prompt, "1. Analysis: x\n2. Recommendation: place next to the lamp\n3. Rationale: y") << "\n";
  d = MakeReasoner(o)->Decide(q, AblationConfig::kS3);
  EXPECT_TRUE(d.fallback);
  EXPECT_NE(d.fallback_reason.find("answer: "), std::string::npos) << d.fallback_reason;
  EXPECT_EQ(d.location, "A");

  // without the fallback the failure is the decision
  o.fallback_to_embedded = false;
  d = MakeReasoner(o)->Decide(q, AblationConfig::kS3);
  EXPECT_FALSE(d.ok());
  EXPECT_NE(d.error.find("replay: answer: "), std::string::npos) << d.error;

  // a good answer whose object is not at a candidate location
  std::ofstream(replay_file) << ReplayLine(BuildPrompt(PromptTemplate::LoadDefault(), VisibleQuery(q, AblationConfig::kS3), AblationConfig::kS3),
                                           "1. Analysis: x\n2. Recommendation: place next to ruler\n3. Rationale: y")
                             << "\n";
  auto with_candidates = q;
  with_candidates.candidates = {"A"};
  o.fallback_to_embedded = true;
  d = MakeReasoner(o)->Decide(with_candidates, AblationConfig::kS3);
  // the prompt differs only in what the model may not see, so the candidates change nothing in it
  EXPECT_TRUE(d.fallback);
  EXPECT_NE(d.fallback_reason.find("not one of the candidates"), std::string::npos) << d.fallback_reason;
  EXPECT_EQ(d.location, "A");
}

TEST(TextBackends, ReplayFilesWithBadLinesAreRefusedNamingTheLine) {
  const auto f = testing_files::ProcessTempPath("reasoner_test", "bad_replay.jsonl");
  std::ofstream(f) << ReplayLine("p", "a") << "\n{\"prompt\": \"p\"\n";
  try {
    ReadReplayFile(f);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(f.string() + ":2"), std::string::npos) << e.what();
  }
  std::ofstream(f) << "{\"prompt\": \"p\"}\n";
  EXPECT_THROW(ReadReplayFile(f), InputError);
}

TEST(OpenAiBackend, CachesRepliesAndFallsBackWithoutLeakingTheKey) {
  ::setenv("HITF_LLM_API_KEY", kKey, 1);
  const auto q = ColorQuery();
  std::atomic<bool> failing{false};
  FakeLlmServer server([&](int, const httplib::Request&, httplib::Response& res) {
    if (failing) {
      res.status = 500;
      res.set_content(std::string("boom ") + kKey, "text/plain");
      return;
    }
    res.set_content(Completion("**1. Analysis:** groups by colour\n**2. Recommendation:** place next to Mug.\n**3. Rationale:** red"),
                    "application/json");
  });
  const auto cache = testing_files::ProcessTempPath("reasoner_test", "cache.db");
  std::filesystem::remove(cache);
  ReasonerOptions o;
  o.backend = "openai";
  o.llm = FastConfig(server.url());
  o.llm.total_budget_s = 1.0;
  o.llm_cache = cache;
  o.cache_mode = memory::CacheMode::kReadWrite;
  auto r = MakeReasoner(o);
  auto d = r->Decide(q, AblationConfig::kS3);
  ASSERT_TRUE(d.ok()) << d.error;
  EXPECT_EQ(d.backend, "openai");
  EXPECT_EQ(d.next_to, "mug");
  EXPECT_FALSE(d.cache_hit);
  EXPECT_EQ(server.requests(), 1);
  // a rerun (a new process, as it were) is answered from the cache: no request
  auto rerun = MakeReasoner(o);
  d = rerun->Decide(q, AblationConfig::kS3);
  EXPECT_TRUE(d.cache_hit);
  EXPECT_EQ(d.next_to, "mug");
  EXPECT_EQ(server.requests(), 1);
  // a different config is a different prompt: a miss, and the server fails: fallback
  failing = true;
  d = rerun->Decide(q, AblationConfig::kS2);
  ASSERT_TRUE(d.ok());
  EXPECT_TRUE(d.fallback);
  EXPECT_EQ(d.backend, "embedded");
  EXPECT_NE(d.fallback_reason.find("llm http_status"), std::string::npos) << d.fallback_reason;
  EXPECT_EQ(PlacementDecisionToJson(d).dump().find(kKey), std::string::npos);
  EXPECT_EQ(o.ToJson().dump().find(kKey), std::string::npos);
  ::unsetenv("HITF_LLM_API_KEY");
}

}  // namespace
}  // namespace hitf::reasoning
