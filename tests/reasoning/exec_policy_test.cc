// The exec backend (a policy in another process, JSONL over a pipe) and the callable backend:
// answers, the visible query, the handshake, and crashes, hangs and garbage that never stop a run.
#include <chrono>
#include <fstream>

#include <gtest/gtest.h>

#include "reasoning/reasoning.h"
#include "tests/test_files.h"

namespace hitf::reasoning {
namespace {

using testing_files::TestTempDir;
using testing_files::WriteTestFile;

constexpr const char* kHandshake = "read hello\necho '{\"protocol\":\"hitf-policy\",\"version\":1,\"name\":\"test\"}'\n";

PlacementQuery DeskQuery() {
  PlacementQuery q;
  q.user_id = "u1";
  q.current_objects = {{"red mug", {{"color", "red"}}, "B"}, {"pen", {{"color", "blue"}}, "C"}};
  q.history = {{"banana", {{"color", "yellow"}}, "C"}};
  q.candidates = {"A", "B", "C"};
  q.new_object = {"lemon", {{"color", "yellow"}, {"category", "fruit"}}, ""};
  return q;
}

/// An exec reasoner running the shell script `body` (after the handshake) from `dir`.
std::unique_ptr<Reasoner> ShellPolicy(const std::filesystem::path& dir, const std::string& body, double timeout_s = 5,
                                      bool fallback = true, int max_restarts = 3) {
  const auto script = WriteTestFile(dir / "policy.sh", std::string(kHandshake) + body);
  ReasonerOptions o;
  o.backend = "exec";
  o.policy.command = "cd " + dir.string() + " && sh " + script.string();
  o.policy.timeout_s = timeout_s;
  o.policy.max_restarts = max_restarts;
  o.policy.stderr_log = dir / "policy.stderr.log";
  o.fallback_to_embedded = fallback;
  return MakeReasoner(o);
}

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(ExecPolicy, DecidesWithThePolicysAnswerOnTheQueryTheConfigMaySee) {
  const auto dir = TestTempDir("exec");
  auto r = ShellPolicy(dir, "while read q; do echo \"$q\" >> queries.jsonl; echo '{\"location\": \"C\", \"next_to\": \"pen\", \"rationale\": \"r\"}'; done\n");
  EXPECT_EQ(r->name(), "exec");
  const auto d = r->Decide(DeskQuery(), AblationConfig::kS1);
  ASSERT_TRUE(d.ok()) << d.error;
  EXPECT_FALSE(d.fallback) << d.fallback_reason;
  EXPECT_EQ(d.backend, "exec");
  EXPECT_EQ(d.location, "C");
  EXPECT_EQ(d.next_to, "pen");
  EXPECT_EQ(d.rationale, "r");
  const auto s3 = r->Decide(DeskQuery(), AblationConfig::kS3);
  ASSERT_TRUE(s3.ok());
  EXPECT_FALSE(s3.fallback) << s3.fallback_reason;

  // what the policy read: the hitf place query as each config sees it, with an id
  std::ifstream in(dir / "queries.jsonl");
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  const auto s1_query = nlohmann::json::parse(line);
  EXPECT_EQ(s1_query["id"], 1);
  EXPECT_TRUE(s1_query["history"].empty());
  EXPECT_FALSE(s1_query["query"].contains("tags"));
  EXPECT_EQ(s1_query["current_objects"][0]["name"], "mug");  // S1 names: the colour word is gone
  EXPECT_NO_THROW(PlacementQueryFromJson(s1_query, "queries.jsonl:1"));  // exactly the hitf place format
  ASSERT_TRUE(std::getline(in, line));
  const auto s3_query = nlohmann::json::parse(line);
  EXPECT_EQ(s3_query["id"], 2);
  EXPECT_EQ(s3_query["history"].size(), 1u);
  EXPECT_EQ(s3_query["query"]["tags"], (nlohmann::json{{"color", "yellow"}}));  // only the attribute head's tags
}

TEST(ExecPolicy, ACrashFallsBackAndTheNextDecisionRestartsThePolicy) {
  const auto dir = TestTempDir("exec");
  // answers one query, then dies
  auto r = ShellPolicy(dir, "read q\necho '{\"location\": \"A\"}'\nread q\necho 'dying' >&2\nexit 3\n", 5, true, 1);
  const auto first = r->Decide(DeskQuery(), AblationConfig::kS3);
  EXPECT_FALSE(first.fallback);
  EXPECT_EQ(first.location, "A");
  const auto second = r->Decide(DeskQuery(), AblationConfig::kS3);
  ASSERT_TRUE(second.ok());
  EXPECT_TRUE(second.fallback);
  EXPECT_EQ(second.backend, "embedded");
  EXPECT_NE(second.fallback_reason.find("exec: exited: it exited with status 3"), std::string::npos) << second.fallback_reason;
  const auto third = r->Decide(DeskQuery(), AblationConfig::kS3);  // restarted: answers again
  EXPECT_FALSE(third.fallback) << third.fallback_reason;
  EXPECT_EQ(third.location, "A");
  const auto fourth = r->Decide(DeskQuery(), AblationConfig::kS3);  // dies again; no restarts left
  EXPECT_TRUE(fourth.fallback);
  const auto fifth = r->Decide(DeskQuery(), AblationConfig::kS3);
  EXPECT_TRUE(fifth.fallback);
  EXPECT_NE(fifth.fallback_reason.find("exec: not_running: stopped after 1 restart"), std::string::npos) << fifth.fallback_reason;
  // its stderr went to the log, with a line per start
  const std::string log = ReadText(dir / "policy.stderr.log");
  EXPECT_NE(log.find("dying"), std::string::npos) << log;
  EXPECT_NE(log.find("--- hitf: starting the policy"), std::string::npos) << log;
}

TEST(ExecPolicy, AHangIsCutAtTheTimeoutAndItsChildrenStopped) {
  const auto dir = TestTempDir("exec");
  auto r = ShellPolicy(dir, "read q\nsleep 30\n", 0.3);
  const auto start = std::chrono::steady_clock::now();
  const auto d = r->Decide(DeskQuery(), AblationConfig::kS3);
  const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(d.ok());
  EXPECT_TRUE(d.fallback);
  EXPECT_NE(d.fallback_reason.find("exec: timeout: no answer within 0.3 s"), std::string::npos) << d.fallback_reason;
  EXPECT_LT(took_s, 5.0);  // a bound far above the 0.3 s timeout: the decision did not wait for the sleep
}

TEST(ExecPolicy, AnExitIsSeenAtOnceThoughAChildOfThePolicyHoldsItsPipe) {
  const auto dir = TestTempDir("exec");
  // the background sleep keeps the policy's stdout open after the policy itself has exited
  auto r = ShellPolicy(dir, "read q\nsleep 30 &\nexit 3\n", 10);
  const auto start = std::chrono::steady_clock::now();
  const auto d = r->Decide(DeskQuery(), AblationConfig::kS3);
  const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(d.ok());
  EXPECT_TRUE(d.fallback);
  EXPECT_NE(d.fallback_reason.find("exited with status 3"), std::string::npos) << d.fallback_reason;
  EXPECT_LT(took_s, 5.0) << "reported as an exit, not as a timeout after 10 s";
}

TEST(ExecPolicy, TerminalEscapesInAnAnswerNeverReachTheDecision) {
  const auto dir = TestTempDir("exec");
  auto r = ShellPolicy(dir, "while read q; do printf '%s\\n' '{\"location\": \"C\", \"rationale\": \"\\u001b[2Jgone\", \"analysis\": \"a\\nb\"}'; done\n");
  const auto d = r->Decide(DeskQuery(), AblationConfig::kS1);
  ASSERT_TRUE(d.ok()) << d.error;
  EXPECT_FALSE(d.fallback) << d.fallback_reason;
  EXPECT_EQ(d.rationale, "?[2Jgone") << "the escape that clears a terminal is gone";
  EXPECT_EQ(d.analysis, "a\nb") << "lines stay";
}

TEST(ExecPolicy, ItsStderrLogStopsAtItsCap) {
  const auto dir = TestTempDir("exec_stderr");
  const auto script = WriteTestFile(dir / "policy.sh", std::string(kHandshake) +
                                                           "head -c 3000000 /dev/zero | tr '\\000' x >&2\n"
                                                           "while read q; do echo '{\"location\": \"C\", \"rationale\": \"r\"}'; done\n");
  ReasonerOptions o;
  o.backend = "exec";
  o.policy.command = "sh " + script.string();
  o.policy.stderr_log = dir / "policy.stderr.log";
  o.policy.max_stderr_log_bytes = 100000;
  auto r = MakeReasoner(o);
  const auto d = r->Decide(DeskQuery(), AblationConfig::kS1);
  ASSERT_TRUE(d.ok()) << d.error;
  EXPECT_FALSE(d.fallback) << "a policy whose stderr is dropped still answers: " << d.fallback_reason;
  r.reset();  // stopped: everything it wrote has been read
  const std::string log = ReadText(dir / "policy.stderr.log");
  EXPECT_LE(log.size(), 100000u + 200u) << "the log holds its cap and one line saying so";
  EXPECT_GE(log.size(), 100000u);
  EXPECT_NE(log.find("reached its cap"), std::string::npos);
}

TEST(ExecPolicy, GarbageAndUnusableAnswersFallBackWithTheReason) {
  const auto dir = TestTempDir("exec");
  WriteTestFile(dir / "answers.txt",
                "this is not json\n"
                "[\"B\"]\n"
                "{\"location\": \"Z\"}\n"
                "{\"next_to\": \"sofa\"}\n"
                "{\"error\": \"no idea\"}\n"
                "{\"id\": 999, \"location\": \"A\"}\n"
                "{\"location\": \"A\", \"confidence\": 0.9}\n"
                "{\"location\": 3}\n"
                "{}\n"
                "{\"next_to\": \"pen\"}\n");
  // the n-th answer for the n-th query, counted across restarts
  auto r = ShellPolicy(dir, "while read q; do n=$(cat n 2>/dev/null || echo 0); n=$((n+1)); echo $n > n; sed -n \"${n}p\" answers.txt; done\n", 5, true, 10);
  const std::vector<std::string> expected = {
      "malformed: the answer is not JSON",  "malformed: the answer must be a JSON object", "not one of the candidates",
      "not one of the objects to place next to", "declined: no idea", "not for query",
      "unknown key 'confidence'", "location must be a string", "names no location"};
  for (size_t i = 0; i < expected.size(); ++i) {
    const auto d = r->Decide(DeskQuery(), AblationConfig::kS3);
    ASSERT_TRUE(d.ok()) << i;
    EXPECT_TRUE(d.fallback) << i;
    EXPECT_NE(d.fallback_reason.find(expected[i]), std::string::npos) << i << ": " << d.fallback_reason;
  }
  // next_to alone: the location is the anchor's
  const auto d = r->Decide(DeskQuery(), AblationConfig::kS3);
  EXPECT_FALSE(d.fallback) << d.fallback_reason;
  EXPECT_EQ(d.location, "C");
  EXPECT_EQ(d.next_to, "pen");
}

TEST(ExecPolicy, WithoutAFallbackAFailureIsAnErrorDecision) {
  const auto dir = TestTempDir("exec");
  auto r = ShellPolicy(dir, "while read q; do echo '{\"location\": \"nowhere\"}'; done\n", 5, false);
  const auto d = r->Decide(DeskQuery(), AblationConfig::kS3);
  EXPECT_FALSE(d.ok());
  EXPECT_NE(d.error.find("exec: malformed: location 'nowhere'"), std::string::npos) << d.error;
}

TEST(ExecPolicy, ABigQueryGoesThroughWhole) {
  const auto dir = TestTempDir("exec");
  auto r = ShellPolicy(dir, "head -n 1 | wc -c > size.txt\necho '{\"location\": \"C\"}'\n");
  PlacementQuery q = DeskQuery();
  for (int i = 0; i < 20000; ++i) q.history.push_back({"object number " + std::to_string(i), {{"color", "red"}}, "A"});
  const auto d = r->Decide(q, AblationConfig::kS3);
  EXPECT_FALSE(d.fallback) << d.fallback_reason;
  EXPECT_GT(std::stol(ReadText(dir / "size.txt")), 500000);  // far past a socket's buffer
}

TEST(ExecPolicy, ACommandThatCannotStartOrHandshakeIsAClearInputError) {
  const auto dir = TestTempDir("exec");
  auto expect_error = [&](const std::string& command, const std::string& reason, double startup_s = 5) {
    ReasonerOptions o;
    o.backend = "exec";
    o.policy.command = command;
    o.policy.startup_timeout_s = startup_s;
    o.policy.stderr_log = dir / "log.txt";
    try {
      MakeReasoner(o);
      ADD_FAILURE() << command << ": no error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(reason), std::string::npos) << command << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find("policy.command"), std::string::npos) << e.what();
    }
  };
  expect_error("", "needs a command");
  expect_error("/nonexistent/policy --flag", "exited with status 127");
  expect_error("echo hello", "answered the handshake with 'hello', not JSON");
  expect_error("read h; echo '{\"protocol\": \"other\"}'", "expected {\"protocol\": \"hitf-policy\"");
  expect_error("read h; echo '{\"protocol\": \"hitf-policy\", \"version\": 2}'", "speaks version 2 of the protocol; this hitf speaks version 1");
  expect_error("sleep 30", "timeout", 0.3);
  ReasonerOptions o;
  o.backend = "exec";
  o.policy.command = "cat";
  o.policy.stderr_log = "/nonexistent/dir/log.txt";
  EXPECT_THROW(MakeReasoner(o), InputError);
}

TEST(ExecPolicy, OptionsReadFromJsonWithRangesAndUnknownKeysRefused) {
  const auto o = ReasonerOptions::FromJson(nlohmann::json::parse(R"({"backend": "exec", "policy": {"command": "python3 p.py", "timeout_s": 2,
      "max_restarts": 0}})"), "r.json");
  EXPECT_EQ(o.policy.command, "python3 p.py");
  EXPECT_EQ(o.policy.timeout_s, 2);
  EXPECT_EQ(o.policy.max_restarts, 0);
  EXPECT_EQ(o.ToJson()["policy"]["command"], "python3 p.py");
  for (const char* bad : {R"({"policy": {"cmd": "x"}})", R"({"policy": {"timeout_s": 0}})", R"({"policy": {"max_restarts": -1}})"}) {
    EXPECT_THROW(ReasonerOptions::FromJson(nlohmann::json::parse(bad), "r.json"), InputError) << bad;
  }
}

TEST(CallableReasoner, DecidesThroughTheSameChecksAndAnExceptionFallsBack) {
  int calls = 0;
  auto r = MakeCallableReasoner("python", [&](const nlohmann::json& query) {
    ++calls;
    if (calls == 2) throw std::runtime_error("KeyError: 'query'");
    if (calls == 3) return nlohmann::json{{"location", "Q"}};
    return nlohmann::json{{"location", query["candidates"][0]}, {"id", query["id"]}};
  });
  EXPECT_EQ(r->name(), "python");
  const auto a = r->Decide(DeskQuery(), AblationConfig::kS2);
  EXPECT_FALSE(a.fallback) << a.fallback_reason;
  EXPECT_EQ(a.location, "A");
  EXPECT_EQ(a.backend, "python");
  const auto b = r->Decide(DeskQuery(), AblationConfig::kS2);
  EXPECT_TRUE(b.fallback);
  EXPECT_EQ(b.fallback_reason, "python: raised: KeyError: 'query'");
  const auto c = r->Decide(DeskQuery(), AblationConfig::kS2);
  EXPECT_TRUE(c.fallback);
  EXPECT_NE(c.fallback_reason.find("not one of the candidates"), std::string::npos) << c.fallback_reason;
}

}  // namespace
}  // namespace hitf::reasoning
