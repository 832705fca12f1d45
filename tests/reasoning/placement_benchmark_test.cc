// The embedded reasoner on the text benchmark of tests/data/placement_benchmark.jsonl: small
// scenarios of seen placements and an unseen object, grouped by what the arrangement follows
// (category, color, material, function, mixed rules). Fails when accuracy drops below what the
// reasoner reached when the benchmark was written (see README, "Embedded reasoner").
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <set>

#include <gtest/gtest.h>

#include "reasoning/reasoning.h"

namespace hitf::reasoning {
namespace {

struct Case {
  std::string id, grouping, expected;
  PlacementQuery query;
};

std::vector<Case> LoadBenchmark() {
  const std::string path = std::string(HITF_SOURCE_ROOT) + "/tests/data/placement_benchmark.jsonl";
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  std::vector<Case> cases;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const auto j = nlohmann::json::parse(line);
    cases.push_back({j.at("id"), j.at("grouping"), j.at("expected"),
                     PlacementQueryFromJson(j.at("query"), path + ":" + std::to_string(n))});
  }
  return cases;
}

// accuracy per grouping kind when the floors were set; the test fails below them. Reset on
// 2026-12-15, when the benchmark's category and function tags stopped reaching any config (only
// the attribute head's colour, shape and material are tags): function and mixed groupings then
// rest on the names alone (function 22 -> 20 of 25, mixed 24 -> 22 of 25).
const std::map<std::string, double> kFloor = {
    {"category", 32 / 32.0}, {"color", 22 / 22.0}, {"material", 23 / 23.0}, {"function", 20 / 25.0}, {"mixed", 22 / 25.0}};
constexpr double kOverallFloor = 119 / 127.0;

TEST(PlacementBenchmark, EmbeddedAccuracyPerGroupingStaysAtItsFloor) {
  const auto cases = LoadBenchmark();
  ASSERT_GE(cases.size(), 80u);
  std::set<std::string> scenarios;
  for (const auto& c : cases) scenarios.insert(c.id.substr(0, c.id.find('.')));
  ASSERT_GE(scenarios.size(), 40u);

  auto reasoner = MakeReasoner({});
  std::map<std::string, std::pair<int, int>> per;  // grouping -> (right, total)
  int right = 0, majority_right = 0;
  for (const auto& c : cases) {
    // the baseline printed beside it: the location holding the most seen objects
    std::map<std::string, int> per_location;
    for (const auto& h : c.query.history) ++per_location[h.location];
    for (const auto& o : c.query.current_objects) ++per_location[o.location];
    std::string majority;
    for (const auto& [l, n] : per_location) {
      if (majority.empty() || n > per_location[majority]) majority = l;
    }
    majority_right += majority == c.expected;
    const auto d = reasoner->Decide(c.query, AblationConfig::kS3);
    ASSERT_TRUE(d.ok()) << c.id << ": " << d.error;
    const bool ok = d.location == c.expected;
    right += ok;
    per[c.grouping].first += ok;
    per[c.grouping].second += 1;
    if (!ok) std::cout << "  miss " << c.id << " " << c.query.new_object.name << ": " << d.location << " (expected " << c.expected
                       << ") " << d.rationale << "\n";
  }
  for (const auto& [g, rt] : per) {
    const double acc = double(rt.first) / rt.second;
    std::cout << std::left << std::setw(10) << g << rt.first << "/" << rt.second << " = " << std::fixed << std::setprecision(1)
              << 100 * acc << "%\n";
    ASSERT_TRUE(kFloor.count(g)) << g;
    EXPECT_GE(acc, kFloor.at(g)) << g;
  }
  const double overall = double(right) / cases.size();
  std::cout << "overall   " << right << "/" << cases.size() << " = " << 100 * overall << "%  (majority-location baseline "
            << 100.0 * majority_right / cases.size() << "%)\n";
  EXPECT_GE(overall, kOverallFloor);
}

}  // namespace
}  // namespace hitf::reasoning
