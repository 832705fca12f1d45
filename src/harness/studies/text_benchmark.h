// hitf_harness studies: the text benchmark, placement queries with their expected location, for any reasoner.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/common.h"
#include "reasoning/reasoning.h"

namespace hitf::harness {

/// One query of a text benchmark (tests/data/placement_benchmark.jsonl): a `hitf place` query,
/// the location the person would use, the kind of rule, the kind of name and the split.
struct TextBenchmarkCase {
  std::string id;         // "<scenario>.<n>"
  std::string split;      // "dev" | "test"
  std::string grouping;   // category, subcategory, color, shape, material, function, mixed, exception, ...
  std::string name_kind;  // common | multiword | unfamiliar
  std::string expected;   // one of the query's seen locations
  reasoning::PlacementQuery query;
};
/// Reads a text benchmark (JSONL); InputError naming the file, the line and the field for a
/// malformed line, a missing field, or an expected location no evidence object is at.
std::vector<TextBenchmarkCase> ReadTextBenchmark(const std::filesystem::path& path, const JsonLimits& limits = {});

/// A reasoner's accuracy on a text benchmark, per split and per row ("all", each grouping, and
/// "name: <kind>"), with the majority and random baselines (random: uniform over the seen
/// locations, its expected accuracy) beside it.
struct TextBenchmarkScore {
  struct Row {
    int n = 0, right = 0;
    double majority_right = 0, random_right = 0;  // expected right answers of the baselines
  };
  std::map<std::string, std::map<std::string, Row>> rows;  // split -> row -> tally
  std::map<std::string, int> scenarios;                    // split -> scenarios
  std::map<std::string, double> macro_pct;                 // split -> mean accuracy over the groupings
  std::vector<nlohmann::json> misses;                      // {id, split, object, decided, expected, rationale}
  nlohmann::json ToJson() const;
  /// One markdown table per split.
  std::string Markdown() const;
};
/// Asks `reasoner` every case (seeing what `config` allows) and scores the answers; a decision
/// that fails counts as wrong.
TextBenchmarkScore ScoreTextBenchmark(const std::vector<TextBenchmarkCase>& cases, reasoning::Reasoner& reasoner,
                                      reasoning::AblationConfig config);

}  // namespace hitf::harness
