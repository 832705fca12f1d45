// Reading a results folder of hitf ablation back: its run.json and its decision rows (what hitf
// merge and hitf compare start from).
#pragma once

#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/common.h"
#include "harness/episode.h"

namespace hitf::harness::internal {

/// A results folder as read: run.json and decisions.jsonl's rows, in file order.
struct ResultsFolder {
  std::filesystem::path dir;
  nlohmann::json run;
  std::vector<DecisionRow> rows;
};

/// Reads `dir`; InputError naming the file and field when it is not a folder, lacks run.json (or
/// its summary_inputs and runs: an older hitf) or decisions.jsonl, or a row is malformed.
ResultsFolder ReadResultsFolder(const std::filesystem::path& dir, const JsonLimits& limits = {});

}  // namespace hitf::harness::internal
