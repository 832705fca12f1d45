// The text benchmark (tests/data/placement_benchmark.jsonl) and `hitf textbench`: the embedded
// reasoner per split and kind, beside majority and random, held at the accuracy it reached when it
// was last changed (see docs/backends.md, "The embedded reasoner"); the reader's errors; the CLI on another backend.
#include <fstream>
#include <iostream>
#include <set>

#include <gtest/gtest.h>

#include "harness/studies/text_benchmark.h"
#include "tests/harness/run_command.h"
#include "tests/test_files.h"

namespace hitf::harness {
namespace {

const std::filesystem::path kBenchmark = testing_files::SourceRoot() / "tests" / "data" / "placement_benchmark.jsonl";

// accuracy floors per split when the reasoner was last changed (right answers of the split's queries)
const std::map<std::string, std::pair<int, int>> kFloor = {{"dev", {257, 283}}, {"test", {156, 180}}};

TEST(TextBenchmark, EmbeddedAccuracyPerSplitStaysAtItsFloor) {
  const auto cases = ReadTextBenchmark(kBenchmark);
  ASSERT_GE(cases.size(), 300u);
  auto reasoner = reasoning::MakeReasoner({});
  const TextBenchmarkScore score = ScoreTextBenchmark(cases, *reasoner, reasoning::AblationConfig::kS3);
  std::cout << score.Markdown();
  for (const auto& m : score.misses) {
    if (m["split"] == "dev") std::cout << "  miss " << m["id"].get<std::string>() << " " << m["object"].get<std::string>() << ": "
                                       << m["decided"].get<std::string>() << " (expected " << m["expected"].get<std::string>() << ")\n";
  }
  EXPECT_GE(score.scenarios.at("dev") + score.scenarios.at("test"), 100);
  for (const auto& [split, floor] : kFloor) {
    const auto& all = score.rows.at(split).at("all");
    EXPECT_EQ(all.n, floor.second) << split;
    EXPECT_GE(all.right, floor.first) << split;
    // the baselines stay far below: the benchmark tells a good policy from a bad one
    EXPECT_LT(all.majority_right, 0.5 * all.n) << split;
    EXPECT_LT(all.random_right, 0.5 * all.n) << split;
  }
  for (const char* kind : {"category", "subcategory", "color", "shape", "material", "function", "mixed", "exception"}) {
    EXPECT_GE(score.rows.at("test").at(kind).n, 18) << kind;
  }
}

TEST(TextBenchmark, BadFilesNameTheLineAndField) {
  const auto dir = std::filesystem::temp_directory_path() / ("hitf_textbench_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ifstream in(kBenchmark);
  std::string good;
  std::getline(in, good);
  struct Bad {
    std::string line, expect;
  };
  nlohmann::json wrong_split = nlohmann::json::parse(good), nowhere = wrong_split, extra = wrong_split, kind = wrong_split,
                 no_name = wrong_split;
  wrong_split["split"] = "train";
  nowhere["expected"] = "the moon";
  extra["answer"] = "A";
  kind["name_kind"] = "odd";
  no_name["query"]["query"].erase("name");
  for (auto* j : {&wrong_split, &nowhere, &extra, &kind, &no_name}) (*j)["id"] = "other.1";
  for (const Bad& b : {Bad{"{not json", "bench.jsonl:2: malformed JSON"}, Bad{wrong_split.dump(), "bench.jsonl:2: split: must be dev or test"},
                       Bad{nowhere.dump(), "bench.jsonl:2: expected: 'the moon' is not where any object of the query is"},
                       Bad{extra.dump(), "bench.jsonl:2: answer"}, Bad{kind.dump(), "bench.jsonl:2: name_kind: must be common"},
                       Bad{no_name.dump(), "bench.jsonl:2: query.query.name"}, Bad{good, "bench.jsonl:2: id: '"}}) {
    std::ofstream(dir / "bench.jsonl") << good << "\n" << b.line << "\n";
    try {
      ReadTextBenchmark(dir / "bench.jsonl");
      ADD_FAILURE() << b.line;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(b.expect), std::string::npos) << e.what();
    }
    std::string output;
    EXPECT_EQ(RunCommand(std::string(HITF_BINARY) + " textbench --in " + (dir / "bench.jsonl").string(), output), 2) << output;
    EXPECT_NE(output.find(b.expect), std::string::npos) << output;
  }
  EXPECT_THROW(ReadTextBenchmark(dir / "missing.jsonl"), InputError);
  EXPECT_THROW(ReadTextBenchmark(dir), InputError) << "a folder is not a benchmark";
  std::filesystem::remove_all(dir);
}

TEST(TextBenchmark, TheCliScoresTheBackendItIsGiven) {
  // the majority backend scored by the tool: its policy column is the majority column
  std::string output;
  ASSERT_EQ(RunCommand(std::string(HITF_BINARY) + " textbench --backend majority --split test --json --in " + kBenchmark.string(), output), 0)
      << output;
  const auto j = nlohmann::json::parse(output);
  EXPECT_EQ(j["backend"], "majority");
  ASSERT_FALSE(j["splits"].contains("dev"));
  for (const auto& [row, r] : j["splits"]["test"]["rows"].items()) {
    EXPECT_NEAR(r["accuracy_pct"].get<double>(), r["majority_pct"].get<double>(), 1e-9) << row;
  }
  EXPECT_EQ(j["splits"]["test"]["rows"]["all"]["n"], 180);
  output.clear();
  EXPECT_EQ(RunCommand(std::string(HITF_BINARY) + " textbench --split train", output), 2) << output;
}

}  // namespace
}  // namespace hitf::harness
