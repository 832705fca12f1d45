// hitf compare on results folders written here with known differences: a folder against itself,
// a policy better for every user, and folders that are not of one grid.
#include "harness/compare.h"

#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "common/common.h"
#include "harness/summary.h"

namespace hitf::harness {
namespace {

namespace fs = std::filesystem;

// a results folder of the S1 config: 6 users (3 dev, 3 test), 2 trials each, 3 new objects per
// trial, rated by `likert(user, trial, object)`; `drop_run` leaves one run out of the grid
fs::path WriteFolder(const fs::path& dir, const std::function<int(int, int, int)>& likert, bool drop_run = false) {
  fs::create_directories(dir);
  SummaryInputs in;
  in.protocol = "paper", in.perception = "oracle", in.executor = "kinematic", in.backend = "embedded";
  in.configs = {"S1"};
  in.variants = {{reasoning::AblationConfig::kS1, "S1", "oracle"}};
  in.users_per_split = {{"dev", 3}, {"test", 3}};
  in.episodes = 12, in.grid_runs = 12;
  nlohmann::json runs = nlohmann::json::array();
  std::ofstream rows(dir / "decisions.jsonl");
  for (int u = 0; u < 6; ++u) {
    for (int t = 0; t < 2; ++t) {
      if (drop_run && u == 5 && t == 1) continue;
      const std::string episode = "e" + std::to_string(u) + "_" + std::to_string(t);
      runs.push_back({{"config", "S1"}, {"episode", episode}, {"seed", 0}, {"lighting", "bright"}, {"decisions", 3}, {"index", runs.size()}});
      for (int k = 0; k < 3; ++k) {
        DecisionRow r;
        r.episode = episode, r.config = "S1", r.user = "u" + std::to_string(u), r.believed_user = r.user;
        r.user_split = u < 3 ? "dev" : "test", r.lighting = "bright", r.object = "o" + std::to_string(k), r.step = k;
        r.is_new = true, r.likert = likert(u, t, k), r.execution_likert = r.likert;
        rows << JsonText(r.ToJson()) << "\n";
      }
    }
  }
  std::ofstream(dir / "run.json") << JsonText({{"summary_inputs", in.ToJson()}, {"runs", runs}}, 2);
  return dir;
}

const ComparedGap& Line(const Comparison& c, const std::string& split, const std::string& measure) {
  for (const auto& g : c.gaps) {
    if (g.config == "S1" && g.split == split && g.measure == measure) return g;
  }
  throw std::runtime_error("no line " + split + " " + measure);
}

struct CompareTest : ::testing::Test {
  fs::path root = fs::temp_directory_path() / ("hitf_compare_test_" + std::to_string(::getpid()));
  void TearDown() override { fs::remove_all(root); }
};

TEST_F(CompareTest, AFolderAgainstItselfDiffersByNothingWithPOne) {
  std::mt19937 rng(4);
  std::vector<int> likerts;
  for (int i = 0; i < 36; ++i) likerts.push_back(std::vector<int>{1, 2, 4, 5}[rng() % 4]);
  const auto a = WriteFolder(root / "a", [&](int u, int t, int k) { return likerts[size_t(6 * u + 3 * t + k)]; });
  const Comparison c = CompareResults(a, a);
  EXPECT_EQ(c.points, 36u);
  ASSERT_EQ(c.gaps.size(), 6u);  // all, dev, test x decision, desk
  for (const auto& g : c.gaps) {
    EXPECT_EQ(g.gap.gap_pct, 0.0);
    EXPECT_EQ(g.gap.p_value, 1.0);
    ASSERT_TRUE(g.gap.ci95_clustered_low_pct.has_value());
    EXPECT_EQ(*g.gap.ci95_clustered_low_pct, 0.0);
    EXPECT_EQ(*g.gap.ci95_clustered_high_pct, 0.0);
    EXPECT_FALSE(g.gap.beyond_clustered_ci);
  }
  EXPECT_NE(c.Markdown().find("| S1 | all | decision |"), std::string::npos);
  EXPECT_EQ(c.ToJson()["gaps"].size(), 6u);
}

TEST_F(CompareTest, APolicyBetterForEveryUserIsFoundWithTheExactSignFlipP) {
  // B rates one Likert step higher at every second point of every user (2 -> 4 is 40 points)
  const auto a = WriteFolder(root / "a", [](int, int, int) { return 2; });
  const auto b = WriteFolder(root / "b", [](int, int t, int k) { return (t + k) % 2 ? 4 : 2; });
  const Comparison c = CompareResults(a, b);
  const ComparedGap& all = Line(c, "all", "decision");
  EXPECT_DOUBLE_EQ(all.a_pct, 40.0);
  EXPECT_GT(all.gap.gap_pct, 0.0);
  EXPECT_TRUE(all.gap.beyond_clustered_ci);
  EXPECT_EQ(all.gap.users, 6u);
  EXPECT_DOUBLE_EQ(all.gap.p_value, 2.0 / 64);  // only "every user as seen" and its mirror are as extreme
  EXPECT_DOUBLE_EQ(Line(c, "dev", "decision").gap.p_value, 2.0 / 8);
  ASSERT_TRUE(all.gap.runs_needed.has_value());
  // the reverse comparison is the mirror image
  const Comparison back = CompareResults(b, a);
  EXPECT_DOUBLE_EQ(Line(back, "all", "decision").gap.gap_pct, -all.gap.gap_pct);
}

TEST_F(CompareTest, FoldersOfAnotherGridOrWithoutDecisionsAreRefused) {
  const auto a = WriteFolder(root / "a", [](int, int, int) { return 5; });
  const auto short_grid = WriteFolder(root / "short", [](int, int, int) { return 5; }, true);
  try {
    CompareResults(a, short_grid);
    FAIL() << "a folder of another grid was compared";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("grid"), std::string::npos) << e.what();
  }
  fs::create_directories(root / "empty");
  EXPECT_THROW(CompareResults(a, root / "empty"), InputError);
  fs::remove(root / "short" / "decisions.jsonl");
  try {
    CompareResults(a, short_grid);
    FAIL() << "a folder without decisions was compared";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("decisions.jsonl"), std::string::npos) << e.what();
  }
  CompareOptions bad;
  bad.detect_pct = 0;
  EXPECT_THROW(CompareResults(a, a, bad), InputError);
}

}  // namespace
}  // namespace hitf::harness
