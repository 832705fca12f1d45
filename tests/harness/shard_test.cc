// Scale-out: shards of the grid merged with hitf merge, and --jobs workers, give the unsharded
// run's decisions, ratings and tables; bad merges are refused; --shard reads Slurm and Kubernetes.
#include <signal.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/videoio.hpp>

#include "harness/experiment.h"
#include "tests/harness/run_command.h"
#include "tests/harness/two_users.h"
#include "tests/test_files.h"

namespace hitf::harness {
namespace {

std::string QuickShardRun(const std::filesystem::path& users, const std::filesystem::path& out, const std::string& extra) {
  return std::string(HITF_BINARY) + " ablation --quick --configs S1,S3 --perception oracle --identity oracle --executor kinematic --users " +
         users.string() + " --out " + out.string() + " " + extra;
}

/// `json` without what differs between identical runs: wall-clock times and how the work was split.
nlohmann::json WithoutClocks(nlohmann::json json) {
  if (json.is_object()) {
    for (const char* key : {"wall_s", "latency_all", "latency_reasoner", "latency_new", "plan_ms_median", "wall_s_median", "shards",
                            "latency_ms", "perception_ms", "memory_ms", "reasoning_ms", "plan_ms", "execution_wall_s", "time", "stages_s"}) {
      json.erase(key);
    }
    for (auto& [k, v] : json.items()) v = WithoutClocks(v);
  } else if (json.is_array()) {
    for (auto& v : json) v = WithoutClocks(v);
  }
  return json;
}

std::vector<nlohmann::json> Decisions(const std::filesystem::path& out) {
  std::vector<nlohmann::json> rows;
  std::ifstream in(out / "decisions.jsonl");
  for (std::string line; std::getline(in, line);) rows.push_back(WithoutClocks(nlohmann::json::parse(line)));
  return rows;
}

class Sharding : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::filesystem::path(std::filesystem::temp_directory_path() / ("hitf_shard_" + std::to_string(getpid())));
    std::filesystem::remove_all(*dir_);
    users_ = new std::filesystem::path(TwoUsers(*dir_ / "users"));
    std::string output;
    ASSERT_EQ(RunCommand(QuickShardRun(*users_, *dir_ / "whole", "--jobs 1"), output), 0) << output;
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
    delete users_;
  }
  static std::filesystem::path* dir_;
  static std::filesystem::path* users_;
};
std::filesystem::path* Sharding::dir_ = nullptr;
std::filesystem::path* Sharding::users_ = nullptr;

TEST_F(Sharding, ASpecRerunsTheRecordedExperimentExactly) {
  const auto& dir = *dir_;
  std::string output;
  // the recorded run.json, elsewhere: every decision, rating and table again
  ASSERT_EQ(RunCommand(std::string(HITF_BINARY) + " ablation --spec " + (dir / "whole" / "run.json").string() + " --jobs 1 --no-plots --out " +
                           (dir / "again").string(), output), 0) << output;
  EXPECT_EQ(Decisions(dir / "again"), Decisions(dir / "whole"));
  EXPECT_EQ(WithoutClocks(ReadJsonFile(dir / "again" / "summary.json")), WithoutClocks(ReadJsonFile(dir / "whole" / "summary.json")));
  auto spec = ReadJsonFile(dir / "again" / "run.json")["config"], recorded = ReadJsonFile(dir / "whole" / "run.json")["config"];
  EXPECT_EQ(spec["out"], (dir / "again").string());  // the command line's --out over the spec's
  spec.erase("out");
  recorded.erase("out");
  EXPECT_EQ(spec, recorded);
  // an option beside the spec overrides it; a spec with an unknown key is refused, naming it
  ASSERT_EQ(RunCommand(std::string(HITF_BINARY) + " ablation --spec " + (dir / "whole" / "run.json").string() +
                           " --configs S1 --jobs 1 --no-plots --out " + (dir / "s1").string(), output), 0) << output;
  EXPECT_EQ(ReadJsonFile(dir / "s1" / "summary.json")["configs"].size(), 1u);
  auto bad = recorded;
  bad["paper"]["trails_per_user"] = 2;
  const auto bad_file = dir / "bad_spec.json";
  std::ofstream(bad_file) << bad.dump();
  output.clear();
  EXPECT_EQ(RunCommand(std::string(HITF_BINARY) + " ablation --spec " + bad_file.string() + " --out " + (dir / "bad").string(), output), 2);
  EXPECT_NE(output.find(bad_file.string() + ": paper.trails_per_user: unknown key (valid: "), std::string::npos) << output;
}

TEST_F(Sharding, ShardsMergedEqualTheUnshardedRun) {
  const auto& dir = *dir_;
  std::string output;
  for (int k = 1; k <= 3; ++k) {
    ASSERT_EQ(RunCommand(QuickShardRun(*users_, dir / ("shard" + std::to_string(k)), "--jobs 1 --shard " + std::to_string(k) + "/3"), output), 0)
        << output;
  }
  // a shard alone says it is a part
  const auto part = ReadJsonFile(dir / "shard2" / "summary.json");
  EXPECT_FALSE(part["complete"].get<bool>());
  EXPECT_EQ(part["grid_runs"], 4);  // 2 users x 1 trial x S1, S3
  EXPECT_EQ(part["runs"], 1);       // run 1 of 0..3
  output.clear();
  ASSERT_EQ(RunCommand(std::string(HITF_BINARY) + " merge " + (dir / "shard3").string() + " " + (dir / "shard1").string() + " " +
                           (dir / "shard2").string() + " --out " + (dir / "merged").string(), output), 0) << output;
  EXPECT_NE(output.find("| S1 |"), std::string::npos) << output;
  const auto whole = ReadJsonFile(dir / "whole" / "summary.json"), merged = ReadJsonFile(dir / "merged" / "summary.json");
  EXPECT_TRUE(merged["complete"].get<bool>());
  EXPECT_EQ(WithoutClocks(merged), WithoutClocks(whole));
  EXPECT_EQ(Decisions(dir / "merged"), Decisions(dir / "whole"));
  // the stores of every run, and the runs in grid order
  const auto run = ReadJsonFile(dir / "merged" / "run.json");
  ASSERT_EQ(run["runs"].size(), 4u);
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ(run["runs"][i]["index"], i);
  EXPECT_EQ(run["merged_from"].size(), 3u);
  size_t stores = 0;
  for (const auto& f : std::filesystem::recursive_directory_iterator(dir / "merged" / "stores")) stores += f.path().extension() == ".db";
  size_t whole_stores = 0;
  for (const auto& f : std::filesystem::recursive_directory_iterator(dir / "whole" / "stores")) whole_stores += f.path().extension() == ".db";
  EXPECT_EQ(stores, whole_stores);
  EXPECT_GT(stores, 0u);
}

TEST_F(Sharding, JobsGiveTheSameResultsAsOneProcess) {
  const auto& dir = *dir_;
  std::string output;
  ASSERT_EQ(RunCommand(QuickShardRun(*users_, dir / "jobs", "--jobs 2"), output), 0) << output;
  EXPECT_EQ(WithoutClocks(ReadJsonFile(dir / "jobs" / "summary.json")), WithoutClocks(ReadJsonFile(dir / "whole" / "summary.json")));
  EXPECT_EQ(Decisions(dir / "jobs"), Decisions(dir / "whole"));
  EXPECT_TRUE(std::filesystem::exists(dir / "jobs" / "plots" / "satisfaction.png")) << output;  // drawn once, after the merge
  // no scratch left beside the results
  for (const auto& f : std::filesystem::directory_iterator(dir)) EXPECT_EQ(f.path().filename().string().find(".jobs-"), std::string::npos) << f.path();
  // a worker's error is the command's error
  output.clear();
  EXPECT_EQ(RunCommand(QuickShardRun(dir / "no_users", dir / "bad", "--jobs 2"), output), 2) << output;
  EXPECT_NE(output.find("no_users"), std::string::npos) << output;
  EXPECT_FALSE(std::filesystem::exists(dir / "bad"));
}

// --video: an MP4 per run (merged from the workers' folders), one frame per 0.2 s of simulated
// time, and the same decisions and ratings as without it
TEST_F(Sharding, VideoPerRunChangesNothing) {
  const auto& dir = *dir_;
  std::string output;
  ASSERT_EQ(RunCommand(QuickShardRun(*users_, dir / "video", "--jobs 2 --video"), output), 0) << output;
  EXPECT_EQ(Decisions(dir / "video"), Decisions(dir / "whole"));
  const auto run = ReadJsonFile(dir / "video" / "run.json");
  ASSERT_FALSE(run.at("runs").empty());
  for (const auto& r : run.at("runs")) {
    const auto path = dir / "video" / "videos" / r.at("config").get<std::string>() /
                      (r.at("episode").get<std::string>() + "_seed" + std::to_string(r.at("seed").get<int>()) + ".mp4");
    cv::VideoCapture video(path.string());
    ASSERT_TRUE(video.isOpened()) << path;
    EXPECT_EQ(video.get(cv::CAP_PROP_FRAME_WIDTH), 640) << path;
    const double frames = video.get(cv::CAP_PROP_FRAME_COUNT), expected = r.at("sim_time_s").get<double>() / 0.2;
    EXPECT_NEAR(frames, expected, 0.05 * expected + 3) << path;
    cv::Mat first;
    ASSERT_TRUE(video.read(first)) << path;
    EXPECT_GT(cv::mean(first)[0], 5) << path << ": a black frame";
  }
}

TEST_F(Sharding, MergeRefusesFoldersThatAreNotShardsOfOneGrid) {
  const auto& dir = *dir_;
  std::string output;
  ASSERT_EQ(RunCommand(QuickShardRun(*users_, dir / "s1", "--jobs 1 --shard 1/2"), output), 0) << output;
  ASSERT_EQ(RunCommand(QuickShardRun(*users_, dir / "other", "--jobs 1 --shard 2/2 --commit-policy every_change"), output), 0) << output;
  ASSERT_EQ(RunCommand(QuickShardRun(dir / "users" / "dev", dir / "grid", "--jobs 1 --shard 2/2"), output), 0) << output;
  auto merge = [&](const std::string& folders, const std::string& expected) {
    std::string out;
    EXPECT_EQ(RunCommand(std::string(HITF_BINARY) + " merge " + folders + " --out " + (dir / "m").string(), out), 2) << folders << "\n" << out;
    EXPECT_NE(out.find(expected), std::string::npos) << folders << "\n" << out;
    EXPECT_FALSE(std::filesystem::exists(dir / "m"));
  };
  merge((dir / "s1").string() + " " + (dir / "grid").string(), "not shards of one grid");
  merge((dir / "s1").string() + " " + (dir / "other").string(), "made with other options");
  merge((dir / "s1").string() + " " + (dir / "whole").string(), "is also in");
  merge((dir / "s1").string() + " " + (dir / "s1").string(), "is named twice");
  merge((dir / "users").string(), "not a results folder");
  merge("", "needs the shards' folders");
  // a link in a shard folder is never followed into the merged one
  std::filesystem::copy(dir / "s1", dir / "s1_linked", std::filesystem::copy_options::recursive);
  std::ofstream(dir / "secret.txt") << "secret";
  std::filesystem::create_directories(dir / "elsewhere");
  std::filesystem::copy_file(dir / "secret.txt", dir / "elsewhere" / "secret.txt");
  std::filesystem::remove_all(dir / "s1_linked" / "stores");
  std::filesystem::create_directory_symlink(dir / "elsewhere", dir / "s1_linked" / "stores");
  merge((dir / "s1_linked").string(), "is a link");
  // a tampered run.json is an input error naming the field
  std::filesystem::copy(dir / "s1", dir / "s1_bad", std::filesystem::copy_options::recursive);
  auto run = ReadJsonFile(dir / "s1_bad" / "run.json");
  run["runs"][0]["decisions"] = -5;
  std::ofstream(dir / "s1_bad" / "run.json") << run.dump();
  merge((dir / "s1_bad").string(), "runs[0].decisions: expected a count");
  run["runs"][0]["decisions"] = "three";
  std::ofstream(dir / "s1_bad" / "run.json") << run.dump();
  merge((dir / "s1_bad").string(), "runs[0].decisions: expected a count");
}

// the processes whose command line holds `text`
std::vector<pid_t> ProcessesWith(const std::string& text) {
  std::vector<pid_t> pids;
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(e.path() / "cmdline");
    std::string cmdline((std::istreambuf_iterator<char>(in)), {});
    if (cmdline.find(text) != std::string::npos) pids.push_back(pid_t(std::stol(name)));
  }
  return pids;
}

TEST_F(Sharding, WorkersDieWithTheirParentAndASecondRunOnOneFolderFailsAtOnce) {
  const auto& dir = *dir_;
  const auto out = dir / "killed";
  std::string output;
  // the run in the background; its process id from the shell
  ASSERT_EQ(RunCommand("(" + QuickShardRun(*users_, out, "--jobs 2") + " >/dev/null 2>&1 & echo $! > " + (dir / "parent.pid").string() + ")", output), 0);
  pid_t parent = 0;
  std::ifstream(dir / "parent.pid") >> parent;
  ASSERT_GT(parent, 0);
  const std::string scratch = (dir / (".killed.jobs-" + std::to_string(parent))).string();
  for (int i = 0; i < 200 && ProcessesWith(scratch).size() < 2; ++i) usleep(50000);
  ASSERT_EQ(ProcessesWith(scratch).size(), 2u) << "the two workers did not start";
  // a second run on the same folder fails at once, with the busy code
  output.clear();
  EXPECT_EQ(RunCommand(QuickShardRun(*users_, out, "--jobs 1"), output), 5) << output;
  EXPECT_NE(output.find("another hitf run is writing this folder"), std::string::npos) << output;
  // the parent killed without a chance to clean up: its workers go with it
  ASSERT_EQ(kill(parent, SIGKILL), 0);
  for (int i = 0; i < 100 && !ProcessesWith(scratch).empty(); ++i) usleep(50000);
  EXPECT_TRUE(ProcessesWith(scratch).empty()) << "a worker outlived its parent";
  EXPECT_TRUE(std::filesystem::exists(scratch));
  // the next run sweeps what the killed one left, and writes the folder
  output.clear();
  ASSERT_EQ(RunCommand(QuickShardRun(*users_, out, "--jobs 2"), output), 0) << output;
  EXPECT_FALSE(std::filesystem::exists(scratch)) << "the killed run's scratch folder was not swept";
  EXPECT_TRUE(std::filesystem::exists(out / "run.json"));
}

TEST(ShardSpec, ParsesKOfNAndTheSchedulersEnvironment) {
  const auto s = ParseShard("2/5");
  EXPECT_EQ(s.index, 2);
  EXPECT_EQ(s.count, 5);
  EXPECT_TRUE(s.Selects(1));
  EXPECT_TRUE(s.Selects(6));
  EXPECT_FALSE(s.Selects(2));
  for (const char* bad : {"0/3", "4/3", "1/0", "a/3", "3", "1/3x", "", "/"}) EXPECT_THROW(ParseShard(bad), InputError) << bad;
  for (const char* v : {"SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_COUNT", "JOB_COMPLETION_INDEX"}) unsetenv(v);
  EXPECT_THROW(ParseShard("env"), InputError);
  setenv("SLURM_ARRAY_TASK_ID", "7", 1);
  setenv("SLURM_ARRAY_TASK_MIN", "5", 1);
  setenv("SLURM_ARRAY_TASK_COUNT", "3", 1);
  EXPECT_EQ(ParseShard("env").Text(), "3/3");  // tasks 5, 6, 7 of an array --array=5-7
  unsetenv("SLURM_ARRAY_TASK_COUNT");
  EXPECT_THROW(ParseShard("env"), InputError);
  EXPECT_EQ(ParseShard("env/4").Text(), "3/4");
  for (const char* v : {"SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN"}) unsetenv(v);
  setenv("JOB_COMPLETION_INDEX", "0", 1);
  EXPECT_EQ(ParseShard("env/4").Text(), "1/4");
  EXPECT_THROW(ParseShard("env"), InputError);  // Kubernetes gives no count
  unsetenv("JOB_COMPLETION_INDEX");
  // a stepped array, --array=0-4:2: tasks 0, 2 and 4 are shards 1, 2 and 3 of 3
  setenv("SLURM_ARRAY_TASK_MIN", "0", 1);
  setenv("SLURM_ARRAY_TASK_STEP", "2", 1);
  setenv("SLURM_ARRAY_TASK_COUNT", "3", 1);
  for (const auto& [task, shard] : std::vector<std::pair<const char*, const char*>>{{"0", "1/3"}, {"2", "2/3"}, {"4", "3/3"}}) {
    setenv("SLURM_ARRAY_TASK_ID", task, 1);
    EXPECT_EQ(ParseShard("env").Text(), shard) << "task " << task;
  }
  setenv("SLURM_ARRAY_TASK_ID", "3", 1);
  EXPECT_THROW(ParseShard("env"), InputError) << "task 3 is not in the array";
  for (const char* v : {"SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_STEP", "SLURM_ARRAY_TASK_COUNT"}) unsetenv(v);
}

}  // namespace
}  // namespace hitf::harness
