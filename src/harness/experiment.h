// hitf_harness: the ablation experiment: its options, the grid's shards, running it, merging shards.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/common.h"
#include "harness/episode.h"
#include "harness/protocols.h"
#include "harness/summary.h"
#include "identity/identity.h"
#include "perception/perception.h"
#include "pipeline/pipeline.h"
#include "reasoning/reasoning.h"

namespace hitf::harness {

/// A disjoint slice of the ablation's grid (config x seed x lighting x episode, in that order of
/// nesting): run i of the grid belongs to shard `index` when i % count == index - 1, so shards
/// interleave and take similar work. 1/1 is the whole grid.
struct ShardSpec {
  int index = 1, count = 1;  // 1-based
  bool Selects(size_t run) const { return int(run % size_t(count)) == index - 1; }
  bool whole() const { return count == 1; }
  std::string Text() const { return std::to_string(index) + "/" + std::to_string(count); }
};
/// "K/N" (1 <= K <= N <= 100000); "env" for a Slurm array task (SLURM_ARRAY_TASK_ID minus
/// SLURM_ARRAY_TASK_MIN plus 1, of SLURM_ARRAY_TASK_COUNT); "env/N" for a Kubernetes Indexed Job
/// (JOB_COMPLETION_INDEX plus 1, of N) or a Slurm array of N tasks. InputError naming `field` (and
/// the variable) otherwise.
ShardSpec ParseShard(std::string_view text, const std::string& field = "--shard");

/// Everything an ablation is run with: the experiment spec (experiment_spec.h declares each
/// parameter, its range and its help; run.json records it) and the run's controls (shard, limits, a
/// caller's policy).
struct AblationOptions {
  Protocol protocol = Protocol::kPaper;
  pipeline::CommitPolicy commit_policy = pipeline::CommitPolicy::kTidyUps;
  PaperTrialOptions paper;
  SessionOptions sessions;
  OfficeOptions office;
  std::vector<reasoning::AblationConfig> configs = {reasoning::AblationConfig::kS1, reasoning::AblationConfig::kS2,
                                                    reasoning::AblationConfig::kS3};
  std::filesystem::path users, episodes;   // empty: the shipped scenes/users and scenes/episodes
  int seeds = 1;
  std::vector<std::string> lighting;       // empty: each script's own; else every episode under each, held fixed
  reasoning::ReasonerOptions reasoner;
  /// When set, builds the policy under test (once per config) instead of `reasoner`: how a
  /// program embedding the harness (the Python module) runs a policy of its own. run.json and the
  /// summary then name the reasoner's own backend name.
  std::function<std::unique_ptr<reasoning::Reasoner>()> make_policy;
  std::string perception = "embedded", identity = "embedded", executor = "arm";  // identity: S3's
  bool identity_reference = true;          // also run S3 with the oracle identity ("S3_oracle_identity"), for comparison
  identity::IdentitySetup identity_setup;  // the identifier's model files, vote and matcher
  std::filesystem::path perception_models;  // the embedded perception's model folder (empty: the shipped one)
  perception::OnnxModelFiles onnx_files;    // the onnx perception's user files
  bool depth_noise = true;                 // structured-light depth errors on the desk camera
  bool participants_consent = true;        // a profile that states no consent: a participant recruited with it (or, false, without)
  std::filesystem::path out;               // the results folder
  bool quick = false;                      // the first 3 episodes (paper: 1 trial per user), 1 seed
  bool pictures = false;                   // overview PNGs before and after each tidy, in out/pictures/
  bool video = false;                      // an MP4 per episode run of the overview camera with an overlay, in out/videos/CONFIG/
  ShardSpec shard;                         // which runs of the grid this run makes (the rest: other shards, hitf merge)
  JsonLimits json_limits;                  // caps on the users' and episodes' files
};

/// How far an ablation is: runs done of this run's (or shard's) runs, decisions made so far
/// (baselines included), and the run that just finished.
struct AblationProgress {
  int runs_done = 0, runs_total = 0;
  size_t decisions = 0;
  std::string last;  // "S3 paper_bob_t1"
};

/// One run of the grid: its index in the whole grid, its config as run, episode, seed and lighting.
struct GridRunInfo {
  size_t index = 0;
  std::string config, episode, lighting;
  int seed = 0;
};

/// Code the runner calls around each run of this shard (OMPL's pre- and post-run events): for
/// progress lines, logs, or a caller's own records. Called on the runner's thread; an exception
/// thrown from a hook ends the experiment (nothing is written).
struct ExperimentHooks {
  std::function<void(const GridRunInfo& run)> before_run;
  std::function<void(const GridRunInfo& run, const EpisodeResult& result, const AblationProgress& progress)> after_run;
};

/// The checks of `options.out` a run makes before anything runs: seeds at least 1, an --out given,
/// no input inside it (the run replaces it whole), and a folder that may be replaced. InputError.
void CheckAblationOutput(const AblationOptions& options);
/// Runs every config x seed x lighting x episode of this shard, writes run.json, decisions.csv,
/// decisions.jsonl, summary.json and summary.md into options.out (staged: a failed run leaves the
/// previous folder as it was), and returns the summary.
Summary RunAblation(const AblationOptions& options, const ExperimentHooks& hooks = {});
/// Combines results folders of shards of one grid (`hitf ablation --shard K/N`, or the workers of
/// `--jobs`) into `out`, whose summary is the one the unsharded run writes (wall-clock figures
/// aside): the runs and decisions in grid order, the stores and policy logs copied, the tables
/// computed again. InputError when a folder is not an ablation's, the folders come from different
/// grids, options or code, or two hold the same run. Folders that do not cover the grid give a
/// summary of the runs they hold, marked "complete": false. Writes through a staged folder.
struct MergeOptions {
  JsonLimits limits;             // caps on the folders' files
  std::optional<double> wall_s;  // the summary's wall time; default: the longest folder's (shards run side by side)
};
Summary MergeAblation(const std::vector<std::filesystem::path>& folders, const std::filesystem::path& out, const MergeOptions& options = {});

}  // namespace hitf::harness
