// The ablation's runner: the grid of config x seed x lighting x episode, this shard's part of it,
// one episode run per cell with the hooks around it, and the results folder.
#include "common/output_folder.h"
#include "harness/experiment.h"


#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <map>

#include "harness/experiment_spec.h"
#include "harness/internal/run_record.h"
#include "harness/report.h"
#include "harness/scripts.h"
#include "harness/users.h"
#include "identity/identity.h"
#include "perception/perception.h"
#include "planning/planning.h"
#include "sim/sim.h"

namespace hitf::harness {
namespace {


// the configs as run: S3 with the identity under test and, beside it, S3 with the oracle's
std::vector<Variant> Variants(const AblationOptions& options) {
  std::vector<Variant> out;
  for (auto config : options.configs) {
    const std::string name(reasoning::AblationConfigName(config));
    out.push_back({config, name, config == reasoning::AblationConfig::kS3 ? options.identity : "oracle"});
    if (config == reasoning::AblationConfig::kS3 && options.identity_reference && !identity::IdentityNeedsGroundTruth(options.identity)) {
      out.push_back({config, name + "_oracle_identity", "oracle"});
    }
  }
  return out;
}

// one cell of the grid
struct GridCell {
  size_t variant, episode;
  int seed;
  size_t lighting;
};

// everything the runs need, loaded and checked before the first run starts
struct Experiment {
  AblationOptions options;  // as given, with --quick applied (what run.json records)
  std::filesystem::path users_path, episodes_path;  // the users and episodes read (the shipped ones by default)
  sim::ObjectLibrary library = sim::ObjectLibrary::LoadDefault();
  std::map<std::string, UserProfile> users;
  std::vector<std::vector<EpisodeScript>> per_seed;  // the episodes of each seed (the generated protocols' depend on it)
  std::vector<std::optional<std::string>> lightings;  // none: each script's own
  std::vector<Variant> variants;
  std::vector<GridCell> grid;
  std::vector<size_t> selected;  // this shard's runs, as grid indices
  std::string policy_backend, identity_model = "none (no S3)";

  const EpisodeScript& EpisodeOf(const GridCell& g) const { return per_seed[size_t(g.seed)][g.episode]; }
};

// the policy under test: a built-in backend afresh for every run, so that no cache carries one
// run's queries into another's and a run decides the same in any shard, worker or order (the
// embedded reasoner numbers the features it meets in the order it meets them, and breaks ties by
// those numbers); an exec policy or a caller's callable once per config, a process being costly
// to start (its stderr goes to OUT/policy/CONFIG.stderr.log)
std::unique_ptr<reasoning::Reasoner> MakePolicy(const AblationOptions& options, const std::filesystem::path& stderr_log) {
  if (options.make_policy) return options.make_policy();
  reasoning::ReasonerOptions o = options.reasoner;
  o.policy.stderr_log = stderr_log;
  return reasoning::MakeReasoner(o);
}

// every backend built once before anything runs, so that a bad one (an exec command that does not
// start, a missing model file) fails early; the oracle perception is built per run, with its truth
void CheckBackends(Experiment& x) {
  const AblationOptions& o = x.options;
  x.policy_backend = MakePolicy(o, {})->name();
  if (!perception::PerceptionNeedsGroundTruth(o.perception)) {
    perception::PerceptionSetup setup;
    setup.models_dir = o.perception_models;
    setup.onnx = o.onnx_files;
    perception::MakePerception(o.perception, setup);
  }
  // identity matters where β is (S3): its backend, and the model its templates are made by
  if (std::find(o.configs.begin(), o.configs.end(), reasoning::AblationConfig::kS3) != o.configs.end()) {
    identity::IdentitySetup setup = o.identity_setup;
    setup.truth = [] { return std::optional<std::string>(); };
    x.identity_model = identity::MakeIdentifier(o.identity, setup)->model_id();
  }
  planning::MakeExecutor(o.executor);
}

// the episodes of each seed, and the lightings, checked against the scenes
void LoadEpisodes(Experiment& x) {
  AblationOptions& o = x.options;
  std::vector<EpisodeScript> scripted;
  if (o.protocol == Protocol::kPaper) {
    if (o.quick) o.paper.trials_per_user = 1;
  } else if (o.protocol == Protocol::kSessions) {
    if (o.quick) o.sessions.sessions = 2;
  } else if (o.protocol == Protocol::kOffice) {
    if (o.quick) o.office.days = 1, o.office.visits = 6;
  } else {
    scripted = LoadEpisodes(x.episodes_path, x.users, x.library, o.json_limits);
    if (o.quick && scripted.size() > 3) scripted.resize(3);
  }
  for (int seed = 0; seed < o.seeds; ++seed) {
    if (o.protocol == Protocol::kPaper) x.per_seed.push_back(PaperTrials(x.users, x.library, o.paper, uint64_t(seed)));
    else if (o.protocol == Protocol::kSessions) x.per_seed.push_back(SessionEpisodes(x.users, x.library, o.sessions, uint64_t(seed)));
    else if (o.protocol == Protocol::kOffice) x.per_seed.push_back(MakeOffice(x.users, x.library, o.office, uint64_t(seed)).days);
    else x.per_seed.push_back(scripted);
  }
  // the office's people: refusers with their consent withdrawn, the synthetic gallery members
  if (o.protocol == Protocol::kOffice) x.users = MakeOffice(x.users, x.library, o.office, 0).people;
  for (const auto& l : o.lighting) x.lightings.push_back(l);
  if (x.lightings.empty()) x.lightings.push_back(std::nullopt);
  for (const auto& e : x.per_seed.front()) {
    const auto manifest = sim::SceneManifest::Resolve(e.scene);
    for (const auto& l : o.lighting) {
      if (!manifest.lighting_presets.count(l)) {
        throw InputError("--lighting", "", "unknown preset '" + l + "' (valid: " + JoinNames(KeysOf(manifest.lighting_presets)) + ")");
      }
    }
  }
}

// the grid in order, config x seed x lighting x episode, and this shard's part of it
void BuildGrid(Experiment& x) {
  x.variants = Variants(x.options);
  for (size_t v = 0; v < x.variants.size(); ++v) {
    for (int seed = 0; seed < x.options.seeds; ++seed) {
      for (size_t l = 0; l < x.lightings.size(); ++l) {
        for (size_t e = 0; e < x.per_seed[size_t(seed)].size(); ++e) x.grid.push_back({v, e, seed, l});
      }
    }
  }
  for (size_t i = 0; i < x.grid.size(); ++i) {
    if (x.options.shard.Selects(i)) x.selected.push_back(i);
  }
}

Experiment Prepare(const AblationOptions& options) {
  Experiment x;
  x.options = options;
  AblationOptions& o = x.options;
  x.users_path = o.users.empty() ? DataRoot() / "scenes" / "users" : o.users;
  x.episodes_path = o.episodes.empty() ? DataRoot() / "scenes" / "episodes" : o.episodes;
  if (o.quick) o.seeds = 1;
  AblationOptions resolved = o;  // the folders read, checked against the results folder
  resolved.users = x.users_path;
  resolved.episodes = x.episodes_path;
  CheckAblationOutput(resolved);
  x.users = LoadUsers(x.users_path, o.json_limits);
  LoadEpisodes(x);
  CheckBackends(x);
  BuildGrid(x);
  return x;
}

// the arm's desk camera, calibrated once per scene the runs use (every run of a scene, in every
// shard, uses the same fit: its seed is the scene's)
std::map<std::string, planning::CalibrationResult> CalibrateScenes(const Experiment& x) {
  std::map<std::string, planning::CalibrationResult> calibrations;
  if (!planning::ExecutorNeedsCalibration(x.options.executor)) return calibrations;
  for (size_t i : x.selected) {
    const auto& e = x.EpisodeOf(x.grid[i]);
    if (calibrations.count(e.scene)) continue;
    calibrations[e.scene] = CalibrateDeskCamera(sim::SceneManifest::Resolve(e.scene), x.library, DeskCalibrationSeed(e.scene));
  }
  return calibrations;
}

// how one cell of the grid is run
RunOptions RunOptionsFor(const Experiment& x, const GridCell& g, const std::filesystem::path& out,
                         const std::map<std::string, planning::CalibrationResult>& calibrations) {
  const AblationOptions& o = x.options;
  const Variant& variant = x.variants[g.variant];
  RunOptions ro;
  ro.config = variant.config;
  ro.config_label = variant.name;
  ro.seed = uint64_t(g.seed);
  ro.lighting = x.lightings[g.lighting];
  ro.perception = o.perception;
  ro.perception_models = o.perception_models;
  ro.onnx_files = o.onnx_files;
  ro.depth_noise = o.depth_noise;
  ro.participants_consent = o.participants_consent;
  ro.identity = variant.identity;
  ro.identity_setup = o.identity_setup;
  ro.executor = o.executor;
  if (auto c = calibrations.find(x.EpisodeOf(g).scene); c != calibrations.end()) ro.calibrated_desk_camera = c->second.world_T_camera;
  ro.commit_policy = o.commit_policy;
  if (o.protocol != Protocol::kTidy) {
    // the generated protocols' arranging is set-up, not under study: quick moves, and a short
    // watch after a decision (the user corrects or takes the object away)
    ro.new_only = true;
    ro.human_move_s = 0.25;
    ro.after_tidy_s = 1.0;
  }
  ro.store_dir = out / "stores" / variant.name;
  if (o.pictures) ro.pictures_dir = out / "pictures" / variant.name;
  if (o.video) ro.video_dir = out / "videos" / variant.name;
  return ro;
}

// run.json's entry of a finished run
nlohmann::json RunEntry(const GridRunInfo& info, const EpisodeResult& result) {
  return {{"index", info.index}, {"episode", info.episode}, {"config", info.config}, {"seed", info.seed},
          {"lighting", info.lighting}, {"decisions", result.decisions.size()}, {"sim_time_s", result.sim_time_s},
          {"wall_s", result.wall_s}, {"snapshots", result.snapshots_committed}, {"phantom_decisions", result.phantom_decisions},
          {"extra_decisions", result.extra_decisions}, {"reused_looks", result.reused_looks}, {"face_frames", result.face_frames},
          {"stranger_writes", result.stranger_writes},
          {"identity_windows", result.identity_windows.ToJson()}, {"stages_s", result.stages.ToJson()}};
}

// what the runs produced
struct Outcome {
  std::vector<DecisionRow> rows;
  nlohmann::json runs = nlohmann::json::array();
  std::string renderer;
  nlohmann::json calibration = nlohmann::json::object();  // the desk camera's fit per scene (run.json)
};

// every selected run in grid order, with the hooks around each
Outcome RunSelected(const Experiment& x, const std::filesystem::path& out, const ExperimentHooks& hooks) {
  const auto calibrations = CalibrateScenes(x);
  Outcome outcome;
  for (const auto& [scene, c] : calibrations) outcome.calibration[scene] = c.ToJson();
  std::unique_ptr<reasoning::Reasoner> reasoner;  // the policy under test: per run, or per config (see MakePolicy)
  size_t reasoner_variant = x.variants.size();
  const bool policy_per_config = x.options.make_policy || reasoning::ReasonerRunsAsProcess(x.options.reasoner.backend);
  std::unique_ptr<sim::Renderer> gl_between_runs;  // one GL context for all of this process's runs
  AblationProgress progress{0, int(x.selected.size()), 0, ""};
  for (size_t i : x.selected) {
    const GridCell& g = x.grid[i];
    const Variant& variant = x.variants[g.variant];
    const EpisodeScript& e = x.EpisodeOf(g);
    const GridRunInfo info{i, variant.name, e.name, x.lightings[g.lighting].value_or(e.lighting), g.seed};
    if (hooks.before_run) hooks.before_run(info);
    if (reasoner_variant != g.variant || !policy_per_config) {
      std::filesystem::path policy_log;
      if (reasoning::ReasonerRunsAsProcess(x.options.reasoner.backend) && !x.options.make_policy) {
        std::filesystem::create_directories(out / "policy");
        policy_log = out / "policy" / (variant.name + ".stderr.log");
      }
      reasoner.reset();  // the last config's policy process ends before the next one starts
      reasoner = MakePolicy(x.options, policy_log);
      reasoner_variant = g.variant;
    }
    auto result = RunEpisode(e, x.users, RunOptionsFor(x, g, out, calibrations), *reasoner, x.library, &gl_between_runs);
    outcome.runs.push_back(RunEntry(info, result));
    outcome.rows.insert(outcome.rows.end(), result.decisions.begin(), result.decisions.end());
    outcome.renderer = result.renderer;
    ++progress.runs_done;
    progress.decisions = outcome.rows.size();
    progress.last = variant.name + " " + e.name;
    if (hooks.after_run) hooks.after_run(info, result, progress);
  }
  return outcome;
}

SummaryInputs InputsOf(const Experiment& x) {
  SummaryInputs in;
  in.protocol = ProtocolName(x.options.protocol);
  in.perception = x.options.perception;
  in.executor = x.options.executor;
  in.backend = x.policy_backend;
  for (auto c : x.options.configs) in.configs.emplace_back(reasoning::AblationConfigName(c));
  in.variants = x.variants;
  for (const auto& [_, u] : x.users) ++in.users_per_split[u.split.empty() ? "none" : u.split];
  in.episodes = x.per_seed.front().size();
  in.grid_runs = x.grid.size();
  return in;
}

// run.json: the tool, the machine, the seeds, the backends, the options and every run
nlohmann::json RunJson(const Experiment& x, const Outcome& outcome, const SummaryInputs& inputs, const std::string& started, double wall_s) {
  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  nlohmann::json seeds = nlohmann::json::array(), episode_seeds = nlohmann::json::object();
  for (int s = 0; s < x.options.seeds; ++s) seeds.push_back(s);
  for (const auto& e : x.per_seed.front()) episode_seeds[e.name] = e.seed;
  const AblationOptions& o = x.options;
  return {{"tool", "hitf"}, {"version", ToolVersion()}, {"git_revision", GitRevision()}, {"mujoco_version", sim::MujocoVersion()},
          {"cpu", internal::CpuModel()}, {"host", host}, {"seeds", seeds}, {"episode_seeds", episode_seeds},
          {"backends", {{"reasoner", x.policy_backend}, {"perception", o.perception}, {"identity", o.identity},
                        {"identity_model", x.identity_model}, {"executor", o.executor}, {"gl", outcome.renderer}}},
          {"calibration", outcome.calibration}, {"config", ExperimentSpecJson(x.options)}, {"started", started}, {"finished", internal::NowIso()},
          {"wall_s", wall_s}, {"shard", o.shard.Text()}, {"summary_inputs", inputs.ToJson()}, {"runs", outcome.runs}};
}

}  // namespace

void CheckAblationOutput(const AblationOptions& options) {
  if (options.seeds < 1) throw InputError("--seeds", "", "must be at least 1");
  if (options.out.empty()) throw InputError("--out", "", "a results folder is needed");
  // the results folder is replaced whole: nothing the run reads or keeps may live in it
  RefuseInputsInside({{"--users", options.users}, {"--episodes", options.episodes}, {"--llm-cache", options.reasoner.llm_cache},
                      {"--replay", options.reasoner.replay_file}, {"--prompt-template", options.reasoner.prompt_template}},
                     options.out);
  StagedFolder::CheckReplaceable(options.out, "ablation");
}

Summary RunAblation(const AblationOptions& options, const ExperimentHooks& hooks) {
  const Experiment x = Prepare(options);
  // everything is written into a staging sibling and swapped in at the end: a run that fails
  // leaves the previous results folder as it was
  StagedFolder staged(x.options.out, "ablation");
  const std::string started = internal::NowIso();
  const auto wall_start = std::chrono::steady_clock::now();
  const Outcome outcome = RunSelected(x, staged.path(), hooks);
  const SummaryInputs inputs = InputsOf(x);
  Summary summary = Summarize(inputs, outcome.rows, outcome.runs, x.library);
  summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  WriteResultsFolder(staged, RunJson(x, outcome, inputs, started, summary.wall_s), outcome.rows, summary);
  return summary;
}

}  // namespace hitf::harness
