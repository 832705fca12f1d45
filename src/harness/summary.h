// hitf_harness: the ablation's tables as typed values. Summarize computes them from the decision
// rows and runs (for a run and for merged shards alike); ToJson gives summary.json, whose shape
// docs/summary.schema.json describes; report.h turns them into markdown.
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "harness/episode.h"
#include "reasoning/reasoning.h"
#include "sim/sim.h"
#include "stats/clustered.h"

namespace hitf::harness {

/// The version of summary.json's shape; raised whenever a field changes meaning or goes away.
constexpr int kSummarySchemaVersion = 1;

/// How every clustered interval of a summary is drawn (recorded in summary.json's "intervals").
inline constexpr stats::BootstrapOptions kSummaryBootstrap{};

/// A satisfaction figure: the mean Likert as % of 5 with two 95 % intervals: the clustered one
/// (a bootstrap that resamples users, then trials within them: the one to judge by; absent with
/// one user of one trial) and the independent one (normal approximation, decisions taken as
/// independent draws: too narrow, kept for comparison), and the share of ratings 4-5. ToJson
/// gives {"n": 0} for none.
struct Satisfaction {
  size_t n = 0;
  double pct = 0, ci95_pct = 0, share_4_5_pct = 0, mean_likert = 0;
  std::optional<double> ci95_clustered_low_pct, ci95_clustered_high_pct;
  nlohmann::json ToJson() const;
};

/// New-object satisfaction overall and per evidence stratum ("inferable", "not_inferable").
struct Scores {
  Satisfaction new_objects;
  std::map<std::string, Satisfaction> by_stratum;
  nlohmann::json ToJson() const;
};

/// A baseline's scores on the policy's decision points; the random one's are over its draws, with
/// its analytic expectation beside them. `normalized_score` as ConfigSummary's.
struct BaselineSummary {
  Scores scores;
  std::optional<double> analytic_pct;  // random only
  int draws_per_decision = 0;          // random only
  std::optional<double> normalized_score;
  nlohmann::json ToJson() const;
};

/// The scores of one user split (dev or test) with the baselines on the same points.
struct SplitSummary {
  Scores scores;
  std::map<std::string, BaselineSummary> baselines;
  std::optional<double> normalized_score;
  nlohmann::json ToJson() const;
};

/// Decision latency (wall clock): the total's median and 95th percentile, the parts' medians.
struct LatencySummary {
  size_t n = 0;
  double median_ms = 0, p95_ms = 0, perception_median_ms = 0, memory_median_ms = 0, reasoning_median_ms = 0;
  nlohmann::json ToJson() const;
};

/// Placements of one object category: placed of attempted.
struct CategoryExecution {
  int placed = 0, attempted = 0;
};

/// The desk as the user finds it beside the decision, on the same rows: both satisfactions and
/// their paired gap (desk - decision, % points of 5, per row) with its independent 95 % interval
/// (half-width) and its clustered one ([low, high]).
struct DeskVersusDecision {
  Satisfaction decision, desk;
  size_t n = 0;
  double gap_pct = 0;
  std::optional<double> gap_ci95_pct;
  std::optional<double> gap_ci95_clustered_low_pct, gap_ci95_clustered_high_pct;
  nlohmann::json ToJson() const;
};

/// What the executor achieved, rated where the objects came to rest. An attempt is a decision the
/// executor was asked to carry out (not: already in place, no free target, never perceived).
struct ExecutionSummary {
  Satisfaction new_objects, all_decisions;
  DeskVersusDecision desk_vs_decision;                    // new objects
  std::map<std::string, DeskVersusDecision> by_split;     // new objects per user split
  int confirmed = 0, retried = 0, made_room = 0, outside_region = 0;  // over the attempts; made_room: decisions that slid objects aside
  std::map<std::string, int> statuses;  // every decision's outcome -> count
  int not_placed = 0, attempted = 0;
  double success_pct = 0;  // placed of attempted
  std::map<std::string, CategoryExecution> by_category;
  double plan_ms_median = 0, wall_s_median = 0;  // over the attempts
  nlohmann::json ToJson() const;
};

/// One config as run: its scores, baselines, splits, execution, and what perception and identity
/// cost it.
struct ConfigSummary {
  Scores scores;                                     // the policy's new-object decisions
  Satisfaction all_decisions;                        // every decision of the policy
  std::map<std::string, BaselineSummary> baselines;  // oracle, random, majority on the same points
  std::optional<double> normalized_score;            // (policy - random) / (oracle - random), random's analytic value
  std::map<std::string, SplitSummary> by_split;      // "dev", "test" (those with decisions)
  ExecutionSummary execution;
  std::string perception_backend;
  int not_perceived = 0, phantom_decisions = 0, extra_decisions = 0;  // objects never seen; decisions not rated
  std::string identity_backend;
  int wrong_user_decisions = 0, unknown_user_decisions = 0, decisions = 0, face_frames = 0;
  int stranger_writes = 0;           // β rows written while a stranger or a refuser sat
  IdentityWindows identity_windows;  // the vote against who sits, summed over the runs
  LatencySummary latency_all, latency_reasoner, latency_new;
  int fallbacks = 0;                                 // the policy failed and the embedded reasoner decided
  std::map<std::string, int> fallback_reasons;       // "exec: timeout" -> count
  std::map<std::string, Satisfaction> by_lighting, by_user;  // all decisions
  std::map<int, Satisfaction> by_session;            // new objects, the sessions protocol's learning curve
  double run_wall_s = 0;                             // the runs' wall-clock seconds, summed (workers side by side count each)
  StageClock stages;                                 // ... by stage (kRunStages), summed over the runs
  nlohmann::json ToJson() const;
};

/// A paired gap between two configs on the same new-object decision points, in points of
/// satisfaction: the mean difference; its independent 95 % interval (half-width, absent for one
/// point) and whether it excludes zero; its clustered interval ([low, high], users then trials
/// resampled) and whether that excludes zero; and the two-sided p-value of a sign-flip
/// permutation over users (each user's differences flipped together).
struct GapSummary {
  size_t n = 0, users = 0;
  double gap_pct = 0;
  std::optional<double> ci95_pct;
  bool beyond_ci = false;
  std::optional<double> ci95_clustered_low_pct, ci95_clustered_high_pct;
  bool beyond_clustered_ci = false;
  double p_value = 1;
  /// What a difference of kSizedGapPct points would need (80 % power, two-sided 0.05), from the
  /// variance of these differences; absent with one user.
  std::optional<stats::RunsNeeded> runs_needed;
  nlohmann::json ToJson() const;
};

/// The difference every gap is sized for (GapSummary::runs_needed), in points of satisfaction.
inline constexpr double kSizedGapPct = 3.0;

/// A decision's trial, the cluster within its user that the clustered intervals resample: one run
/// of the user ("episode|seed|lighting").
std::string TrialOf(const DecisionRow& row);

/// The gap of paired differences (points of satisfaction, one per decision point) with its
/// independent and clustered intervals and its sign-flip p-value; `clustered` holds the same
/// differences under their users and trials. What the summary's gaps and `hitf compare` use.
GapSummary GapOf(const std::vector<double>& differences, const stats::ClusteredSample& clustered);

/// A RunsNeeded as JSON (null when absent): trials_per_user_needed, users_needed and what they
/// come from.
nlohmann::json RunsNeededJson(const std::optional<stats::RunsNeeded>& runs);

/// summary.json's "intervals": what each kind of interval and the p-value are, with the
/// bootstrap's seed and resamples.
nlohmann::json IntervalsJson();

/// A gap over all users and, where they have points, per split.
struct GapRow {
  GapSummary all;
  std::map<std::string, GapSummary> by_split;  // "dev", "test"
  nlohmann::json ToJson() const;
};

/// The paper's Table 3 figures for one config (GPT-4o on a real desk).
struct PaperReference {
  double satisfaction_pct = 0, latency_s = 0;
};

/// The whole table set of an ablation (what summary.json holds).
struct Summary {
  std::string protocol;
  std::map<std::string, ConfigSummary> configs;  // by the config's name as run ("S3_oracle_identity")
  std::map<std::string, GapRow> gaps;            // "S2-S1", "S3-S2", "S3_oracle_identity-S3"
  std::map<std::string, BaselineSummary> baselines;  // the first config's, repeated for the headline
  std::string baselines_config;
  std::map<std::string, PaperReference> paper_reference;
  size_t episodes = 0, runs = 0, grid_runs = 0, decisions = 0;
  bool complete = true;  // the runs cover the grid (false for one shard's folder)
  std::string backend, executor;
  std::map<std::string, int> users;  // users per split
  double wall_s = 0;
  int shards = 0;  // merged folders: how many; 0 for one run
  nlohmann::json ToJson() const;
};

/// One config as run: its name in the results, the ablation config and the identity backend.
struct Variant {
  reasoning::AblationConfig config;
  std::string name, identity;
};

/// What the tables are computed from besides the rows and runs, settled by the options; run.json
/// keeps it ("summary_inputs") so that hitf merge computes the same tables from shards.
struct SummaryInputs {
  std::string protocol, perception, executor, backend;
  std::vector<std::string> configs;  // the ablation configs, in order (their gaps are consecutive)
  std::vector<Variant> variants;     // the configs as run
  std::map<std::string, int> users_per_split;
  size_t episodes = 0, grid_runs = 0;
  nlohmann::json ToJson() const;
  /// Reads ToJson's form back; InputError naming `file` when it is not.
  static SummaryInputs FromJson(const nlohmann::json& json, const std::string& file);
};

/// Computes the tables: the policy's decisions beside the baselines' at the same points, per
/// config, split, stratum, lighting, user and session; the execution; the gaps between configs.
/// `rows` and `runs` (run.json's entries) in grid order; `library` gives the objects' categories.
Summary Summarize(const SummaryInputs& inputs, const std::vector<DecisionRow>& rows, const nlohmann::json& runs,
                  const sim::ObjectLibrary& library);

}  // namespace hitf::harness
