// hitf_harness: comparing two results folders of one grid, policy against policy: per config,
// user split and measure (the decision, the desk as left), the paired difference on the same
// decision points with its clustered interval, a sign-flip p-value over users, and how many
// trials a difference of a given size needs. What `hitf compare` and hitf.compare report.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/common.h"
#include "harness/summary.h"
#include "stats/clustered.h"

namespace hitf::harness {

/// What a comparison asks: the difference whose detection to size (points of satisfaction), the
/// test's level and power, and the input files' limits.
struct CompareOptions {
  double detect_pct = 3.0;
  double alpha = 0.05, power = 0.8;
  JsonLimits limits;
};

/// One line of a comparison: B - A for one config, split ("all", "dev", "test") and measure
/// ("decision": the region decided; "desk": where the object came to rest), on the paired points.
struct ComparedGap {
  std::string config, split, measure;
  double a_pct = 0, b_pct = 0;  // each folder's satisfaction on the paired points
  GapSummary gap;               // B - A; its runs_needed sized for CompareOptions::detect_pct
};

/// Two folders compared.
struct Comparison {
  std::string a, b, protocol;
  CompareOptions options;
  size_t points = 0;  // paired new-object decision points (over every config)
  std::vector<ComparedGap> gaps;
  nlohmann::json ToJson() const;
  /// The comparison as markdown: a table of every line and what it says.
  std::string Markdown() const;
};

/// Compares folder `b` with folder `a` (B - A). InputError (exit 2 in the CLI) naming the file and
/// field when either is not a results folder of hitf ablation, or when the two are not comparable:
/// another protocol, other configs or users, another grid of runs (config, episode, seed,
/// lighting), or decision points that do not pair one to one.
Comparison CompareResults(const std::filesystem::path& a, const std::filesystem::path& b, const CompareOptions& options = {});

}  // namespace hitf::harness
