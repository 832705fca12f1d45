// Policies from outside through hitf ablation --backend exec: the example policies of
// tools/policies give the same ratings in Python and in C++, and a policy that crashes, hangs or
// prints garbage never stops a run.
#include <fstream>
#include <map>
#include <tuple>

#include <gtest/gtest.h>

#include "harness/rater.h"
#include "tests/harness/run_command.h"
#include "tests/harness/two_users.h"
#include "tests/test_files.h"

namespace hitf::harness {
namespace {

/// The quick paper run on two users with the oracle perception, identity and the kinematic
/// executor: what the policy decides is all that differs between runs.
std::string QuickPolicyRun(const std::filesystem::path& users, const std::filesystem::path& out, const std::string& extra) {
  return std::string(HITF_BINARY) + " ablation --quick --configs S1,S3 --no-identity-reference --perception oracle --identity oracle "
         "--executor kinematic --jobs 1 --users " + users.string() + " --out " + out.string() + " " + extra;
}

using Rating = std::tuple<std::string, std::string, std::string, int>;  // episode, config, object, likert

/// The policy's ratings, in order.
std::vector<Rating> PolicyRatings(const std::filesystem::path& out) {
  std::vector<Rating> ratings;
  std::ifstream in(out / "decisions.jsonl");
  for (std::string line; std::getline(in, line);) {
    const auto r = nlohmann::json::parse(line);
    if (r["policy"] != "policy") continue;
    EXPECT_FALSE(r["decided_region"].get<std::string>().empty()) << line;  // every decision made
    ratings.emplace_back(r["episode"], r["config"], r["object"], r["likert"].get<int>());
  }
  return ratings;
}

TEST(ExecPolicyAblation, TheExamplePoliciesGiveTheSameRatingsInPythonAndCpp) {
  const auto dir = testing_files::TestTempDir("policy");
  const auto users = TwoUsers(dir / "users");
  const std::string python = "python3 " + (DataRoot() / "tools" / "policies" / "nearest_neighbour.py").string();
  std::string output;
  ASSERT_EQ(RunCommand(QuickPolicyRun(users, dir / "py", "--backend exec --policy-cmd '" + python + "'"), output), 0) << output;
  ASSERT_EQ(RunCommand(QuickPolicyRun(users, dir / "cpp", std::string("--policy-cmd ") + HITF_NN_POLICY), output), 0) << output;
  const auto py = PolicyRatings(dir / "py"), cpp = PolicyRatings(dir / "cpp");
  EXPECT_EQ(py.size(), 12u);
  EXPECT_EQ(py, cpp);
  for (const char* run : {"py", "cpp"}) {
    const auto summary = ReadJsonFile(dir / run / "summary.json");
    EXPECT_EQ(summary["backend"], "exec");
    for (const char* config : {"S1", "S3"}) {
      EXPECT_EQ(summary["configs"][config]["fallbacks"], 0) << run << " " << config;
      // one process per config, its stderr in the results folder
      EXPECT_TRUE(std::filesystem::exists(dir / run / "policy" / (std::string(config) + ".stderr.log"))) << run << " " << config;
    }
    EXPECT_EQ(ReadJsonFile(dir / run / "run.json")["config"]["reasoner"]["policy"]["command"].get<std::string>().empty(), false);
  }
  // the policy is not the embedded reasoner: its own decisions, its own ratings
  ASSERT_EQ(RunCommand(QuickPolicyRun(users, dir / "embedded", ""), output), 0) << output;
  EXPECT_NE(PolicyRatings(dir / "embedded"), py);
}

TEST(ExecPolicyAblation, APolicyThatCrashesHangsAndPrintsGarbageNeverStopsTheRun) {
  const auto dir = testing_files::TestTempDir("policy");
  const auto users = TwoUsers(dir / "users");
  // the 2nd query (counted across restarts) crashes it, the 3rd hangs it, the 4th gets garbage
  const auto script = testing_files::WriteTestFile(dir / "flaky.sh",
      "read hello\n"
      "echo '{\"protocol\": \"hitf-policy\", \"version\": 1}'\n"
      "while read q; do\n"
      "  n=$(cat " + (dir / "count").string() + " 2>/dev/null || echo 0); n=$((n+1)); echo $n > " + (dir / "count").string() + "\n"
      "  case $n in 2) echo 'about to crash' >&2; exit 1;; 3) sleep 60;; 4) echo 'lorem ipsum';; *) echo '{\"location\": \"A\"}';; esac\n"
      "done\n");
  std::string output;
  ASSERT_EQ(RunCommand(QuickPolicyRun(users, dir / "out", "--policy-cmd 'sh " + script.string() + "' --policy-timeout 0.5"), output), 0) << output;
  const auto ratings = PolicyRatings(dir / "out");
  EXPECT_EQ(ratings.size(), 12u);  // every decision was made
  const auto summary = ReadJsonFile(dir / "out" / "summary.json");
  const auto& s1 = summary["configs"]["S1"];
  EXPECT_EQ(s1["fallbacks"], 3) << s1.dump();
  EXPECT_EQ(s1["fallback_reasons"], (nlohmann::json{{"exec: exited", 1}, {"exec: timeout", 1}, {"exec: malformed", 1}})) << s1.dump();
  EXPECT_EQ(summary["configs"]["S3"]["fallbacks"], 0);  // its own process, past the failures
  std::ifstream md(dir / "out" / "summary.md");
  const std::string text(std::istreambuf_iterator<char>(md), {});
  EXPECT_NE(text.find("Fallbacks (the policy failed and the embedded reasoner decided; rated as made): S1 3 of 6"), std::string::npos) << text;
  std::ifstream log(dir / "out" / "policy" / "S1.stderr.log");
  const std::string log_text(std::istreambuf_iterator<char>(log), {});
  EXPECT_NE(log_text.find("about to crash"), std::string::npos) << log_text;
}

TEST(ExecPolicyAblation, ACommandThatDoesNotHandshakeStopsTheRunBeforeItStarts) {
  const auto dir = testing_files::TestTempDir("policy");
  const auto users = TwoUsers(dir / "users");
  std::string output;
  EXPECT_EQ(RunCommand(QuickPolicyRun(users, dir / "out", "--policy-cmd 'echo nonsense'"), output), 2) << output;
  EXPECT_NE(output.find("the policy 'echo nonsense' did not start: answered the handshake with 'nonsense', not JSON"), std::string::npos) << output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
  output.clear();
  EXPECT_EQ(RunCommand(std::string(HITF_BINARY) + " ablation --quick --backend exec --users " + users.string() + " --out " + (dir / "out").string(), output), 2);
  EXPECT_NE(output.find("needs a command (--policy-cmd"), std::string::npos) << output;
}

TEST(ExecPolicyPlace, AnswersQueriesThroughThePolicyAndLogsItsStderr) {
  const auto dir = testing_files::TestTempDir("policy");
  testing_files::WriteTestFile(dir / "q.jsonl",
      R"({"id": "a", "current_objects": [{"name": "mug", "location": "B"}], "candidates": ["A", "B"], "query": {"name": "cup"}})" "\n"
      R"({"id": "b", "current_objects": [{"name": "pen", "location": "A"}], "candidates": ["A", "B"], "query": {"name": "pencil"}})" "\n");
  std::string output;
  ASSERT_EQ(RunCommand(std::string(HITF_BINARY) + " place --jsonl --in " + (dir / "q.jsonl").string() + " --policy-cmd " + HITF_NN_POLICY +
                       " --policy-log " + (dir / "log.txt").string(), output), 0) << output;
  std::istringstream lines(output);
  std::string line;
  std::vector<nlohmann::json> answers;
  while (std::getline(lines, line)) answers.push_back(nlohmann::json::parse(line));
  ASSERT_EQ(answers.size(), 2u) << output;
  EXPECT_EQ(answers[0]["id"], "a");
  EXPECT_EQ(answers[0]["location"], "B");
  EXPECT_EQ(answers[0]["backend"], "exec");
  EXPECT_EQ(answers[1]["location"], "A");
  EXPECT_TRUE(std::filesystem::exists(dir / "log.txt"));
}

}  // namespace
}  // namespace hitf::harness
