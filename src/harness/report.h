// hitf_harness: the reporters of an ablation: summary.md from the typed Summary, and the results
// folder's files (run.json, decisions.csv / decisions.jsonl, summary.json, summary.md).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/common.h"
#include "common/output_folder.h"
#include "harness/episode.h"
#include "harness/summary.h"

namespace hitf::harness {

/// The summary's tables as markdown (what summary.md holds and the CLI prints).
std::string SummaryMarkdown(const Summary& summary);

/// `value` with `digits` after the point ("3.14"), as every table prints numbers.
std::string FormatFixed(double value, int digits);

/// A p-value as tables print it: three decimals, "< 0.001" below that (never "0.000").
std::string PValueText(double p);

/// What a gap's runs_needed says in a table cell: "22 (now 3.0)" trials per user, or "none
/// suffices: 131 users (now 17)" when only more users would do; "- (one user)" when absent.
std::string RunsNeededText(const std::optional<stats::RunsNeeded>& runs);

/// Writes decisions.jsonl (DecisionRow::ToJson per line) and decisions.csv (the columns a
/// spreadsheet needs) into `folder`. Throws std::runtime_error when they cannot be written.
void WriteDecisionFiles(const std::filesystem::path& folder, const std::vector<DecisionRow>& rows);

/// Writes a results folder's files into `staged` (run.json, the decisions, summary.json and
/// summary.md), then commits it in place. The one writer of those files for a run and a merge.
void WriteResultsFolder(StagedFolder& staged, const nlohmann::json& run, const std::vector<DecisionRow>& rows, const Summary& summary);

}  // namespace hitf::harness
