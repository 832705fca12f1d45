// The embedded reasoner on the text benchmark of tests/data/placement_benchmark.jsonl: scenarios
// of seen placements (desks and household rooms) and unseen objects, labelled with the kind of
// rule the person follows (category, subcategory, colour, shape, material, function, mixed,
// exception) and split into dev (tuned on) and test (only reported). Prints the per-split,
// per-kind table with the majority and random baselines beside it, and fails when accuracy drops
// below the floors set when the reasoner was last changed (see README, "Embedded reasoner").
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
  std::string id, split, grouping, name_kind, expected;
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
    cases.push_back({j.at("id"), j.at("split"), j.at("grouping"), j.at("name_kind"), j.at("expected"),
                     PlacementQueryFromJson(j.at("query"), path + ":" + std::to_string(n))});
  }
  return cases;
}

struct Tally {
  int right = 0, total = 0;
  double majority = 0, random = 0;  // expected right answers of the baselines
  double pct() const { return total ? 100.0 * right / total : 0; }
};

// accuracy floors per split when the reasoner was last changed; the test fails below them
const std::map<std::string, double> kFloor = {{"dev", 257 / 283.0 - 1e-9}, {"test", 156 / 180.0 - 1e-9}};

TEST(PlacementBenchmark, EmbeddedAccuracyPerSplitAndKindStaysAtItsFloor) {
  const auto cases = LoadBenchmark();
  std::map<std::string, std::set<std::string>> scenarios;
  for (const auto& c : cases) scenarios[c.split].insert(c.id.substr(0, c.id.find('.')));
  ASSERT_GE(cases.size(), 300u);
  ASSERT_GE(scenarios["dev"].size() + scenarios["test"].size(), 100u);

  auto reasoner = MakeReasoner({});
  auto majority = MakeReasoner([] { ReasonerOptions o; o.backend = "majority"; return o; }());
  std::map<std::string, std::map<std::string, Tally>> table;  // split -> kind ("all", kinds, name kinds) -> tally
  for (const auto& c : cases) {
    const auto d = reasoner->Decide(c.query, AblationConfig::kS3);
    ASSERT_TRUE(d.ok()) << c.id << ": " << d.error;
    const bool ok = d.location == c.expected;
    // random: uniform over the seen locations (analytic); majority: the fullest location
    std::set<std::string> locations;
    for (const auto& h : c.query.history) locations.insert(h.location);
    for (const auto& o : c.query.current_objects) locations.insert(o.location);
    const double random = 1.0 / double(locations.size());
    const double by_majority = majority->Decide(c.query, AblationConfig::kS3).location == c.expected;
    for (const std::string& row : {std::string("all"), c.grouping, "name: " + c.name_kind}) {
      Tally& t = table[c.split][row];
      t.right += ok;
      t.total += 1;
      t.majority += by_majority;
      t.random += random;
    }
    if (!ok && c.split == "dev") {
      std::cout << "  miss " << c.id << " " << c.query.new_object.name << ": " << d.location << " (expected " << c.expected
                << ") " << d.rationale << "\n";
    }
  }
  for (const auto& [split, rows] : table) {
    std::cout << "\n| " << split << " (" << scenarios[split].size() << " scenarios) | n | embedded | majority | random |\n|---|---|---|---|---|\n";
    for (const auto& [row, t] : rows) {
      std::cout << "| " << row << " | " << t.total << " | " << std::fixed << std::setprecision(1) << t.pct() << " % | "
                << 100 * t.majority / t.total << " % | " << 100 * t.random / t.total << " % |\n";
    }
  }
  for (const auto& [split, floor] : kFloor) {
    EXPECT_GE(table[split]["all"].pct(), floor) << split;
  }
}

}  // namespace
}  // namespace hitf::reasoning
