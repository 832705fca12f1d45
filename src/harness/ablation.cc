// The ablation: every config x seed x lighting x episode, the results folder and the tables.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <functional>
#include <map>
#include <iomanip>
#include <set>
#include <sstream>

#include "harness/harness.h"
#include "harness/internal/study_util.h"
#include "identity/identity.h"
#include "perception/perception.h"
#include "planning/planning.h"
#include "sim/sim.h"

namespace hitf::harness {
namespace {

std::string NowIso() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  }
  return "unknown";
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * double(v.size() - 1);
  const size_t i = size_t(pos);
  const double f = pos - double(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

using Rows = std::vector<const DecisionRow*>;

// which rating a satisfaction figure is of
enum class Rated {
  kDecision,   // the region the decision names
  kExecution,  // where the object came to rest
  kDraws,      // the random baseline: the mean over its draws at each point (share of 4-5: first draws)
};

// satisfaction % with a 95 % confidence interval (normal approximation), and the share of 4-5
nlohmann::json Satisfaction(const Rows& rows, Rated rated = Rated::kDecision) {
  if (rows.empty()) return {{"n", 0}};
  double sum = 0, sum2 = 0;
  int high = 0;
  for (const auto* r : rows) {
    const double likert = rated == Rated::kExecution ? r->execution_likert : rated == Rated::kDraws ? r->draws_mean_likert : r->likert;
    sum += likert;
    sum2 += likert * likert;
    high += (rated == Rated::kExecution ? r->execution_likert : r->likert) >= 4;
  }
  const double n = double(rows.size());
  const double mean = sum / n;
  const double var = rows.size() > 1 ? (sum2 - n * mean * mean) / (n - 1) : 0;
  const double half = 1.96 * std::sqrt(std::max(var, 0.0) / n);
  return {{"n", rows.size()},
          {"satisfaction_pct", 100 * mean / 5},
          {"ci95_pct", 100 * half / 5},
          {"share_4_5_pct", 100.0 * high / n},
          {"mean_likert", mean}};
}

// the paired gap between two configs on the same new-object decision points (same episode, seed,
// lighting, session, step and object): the mean difference of satisfaction in points with its
// 95 % interval (normal approximation), and whether the interval excludes zero
nlohmann::json PairedGap(const Rows& from, const Rows& to) {
  auto key = [](const DecisionRow* r) {
    return r->episode + "|" + std::to_string(r->seed) + "|" + r->lighting + "|" + std::to_string(r->session) + "|" +
           std::to_string(r->step) + "|" + r->object;
  };
  // a key seen twice on either side cannot be paired and is left out
  std::map<std::string, std::pair<int, int>> before, after;  // key -> (likert, times seen)
  for (const auto* r : from) {
    auto& b = before[key(r)];
    b = {r->likert, b.second + 1};
  }
  for (const auto* r : to) {
    auto& a = after[key(r)];
    a = {r->likert, a.second + 1};
  }
  std::vector<double> d;
  for (const auto& [k, a] : after) {
    if (auto it = before.find(k); it != before.end() && it->second.second == 1 && a.second == 1) {
      d.push_back(100.0 * (a.first - it->second.first) / 5);
    }
  }
  if (d.empty()) return {{"n", 0}};
  const double n = double(d.size());
  double mean = 0, var = 0;
  for (double x : d) mean += x / n;
  if (d.size() < 2) return {{"n", d.size()}, {"gap_pct", mean}, {"ci95_pct", nullptr}, {"beyond_ci", false}};
  for (double x : d) var += (x - mean) * (x - mean) / (n - 1);
  const double half = 1.96 * std::sqrt(var / n);
  return {{"n", d.size()}, {"gap_pct", mean}, {"ci95_pct", half}, {"beyond_ci", mean - half > 0 || mean + half < 0}};
}

nlohmann::json Latency(const Rows& rows) {
  std::vector<double> total, perception, memory, reasoning;
  for (const auto* r : rows) {
    total.push_back(r->latency_ms);
    perception.push_back(r->perception_ms);
    memory.push_back(r->memory_ms);
    reasoning.push_back(r->reasoning_ms);
  }
  return {{"n", rows.size()},
          {"median_ms", Quantile(total, 0.5)},
          {"p95_ms", Quantile(total, 0.95)},
          {"perception_median_ms", Quantile(perception, 0.5)},
          {"memory_median_ms", Quantile(memory, 0.5)},
          {"reasoning_median_ms", Quantile(reasoning, 0.5)}};
}

std::string Csv(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

Rows Where(const Rows& rows, const std::function<bool(const DecisionRow&)>& keep) {
  Rows out;
  for (const auto* r : rows) {
    if (keep(*r)) out.push_back(r);
  }
  return out;
}

// the random floor's expected satisfaction: for each decision, the mean rating over the nine regions
double AnalyticRandomPct(const Rows& rows) {
  double sum = 0;
  int n = 0;
  for (const auto* r : rows) {
    if (r->preferred_region.empty()) continue;
    double mean = 0;
    for (char region = 'A'; region <= 'I'; ++region) mean += LikertOfDistance(RegionDistance(region, r->preferred_region[0]));
    sum += mean / 9;
    ++n;
  }
  return n ? 100 * sum / n / 5 : 0;
}

// new-object satisfaction overall and per stratum
nlohmann::json Scores(const Rows& fresh, Rated rated = Rated::kDecision) {
  nlohmann::json j = {{"new_objects", Satisfaction(fresh, rated)}};
  for (const char* stratum : {"inferable", "not_inferable"}) {
    j["by_stratum"][stratum] = Satisfaction(Where(fresh, [&](const DecisionRow& r) { return r.stratum == stratum; }), rated);
  }
  return j;
}

// a baseline's scores; the random one's over its draws, with its analytic value beside
nlohmann::json BaselineScores(const std::string& name, const Rows& rows) {
  if (name != "random") return Scores(rows);
  nlohmann::json j = Scores(rows, Rated::kDraws);
  j["analytic_pct"] = AnalyticRandomPct(rows);
  j["draws_per_decision"] = kRandomDraws;
  return j;
}

// (policy - random) / (oracle - random) on new-object satisfaction, with random's analytic value
// (its expectation on these decisions, free of the draw's noise); null when undefined
nlohmann::json Normalized(const nlohmann::json& policy, const nlohmann::json& oracle, const nlohmann::json& random) {
  auto pct = [](const nlohmann::json& s) { return s.value("n", 0) ? s.value("satisfaction_pct", 0.0) : std::nan(""); };
  const double p = pct(policy["new_objects"]), o = pct(oracle["new_objects"]);
  const double r = random["new_objects"].value("n", 0) ? random.value("analytic_pct", std::nan("")) : std::nan("");
  if (std::isnan(p) || std::isnan(o) || std::isnan(r) || o - r < 1e-9) return nullptr;
  return (p - r) / (o - r);
}

void WriteDecisions(const std::filesystem::path& out, const std::vector<DecisionRow>& rows) {
  std::ofstream jsonl(out / "decisions.jsonl"), csv(out / "decisions.csv");
  csv << "episode,seed,step,config,policy,user,user_split,believed_user,object,is_new,stratum,source,backend,fallback,next_to,"
         "decided_region,target_region,target_x_m,target_y_m,status,rest_region,rest_x_m,rest_y_m,preferred_region,likert,distance,"
         "execution_likert,execution_distance,lighting,latency_ms,perception_ms,memory_ms,reasoning_ms,failure\n";
  for (const auto& r : rows) {
    jsonl << JsonText(r.ToJson()) << "\n";
    csv << Csv(r.episode) << "," << r.seed << "," << r.step << "," << r.config << "," << r.policy << "," << Csv(r.user) << ","
        << r.user_split << "," << Csv(r.believed_user) << "," << Csv(r.object) << "," << (r.is_new ? 1 : 0) << "," << r.stratum << ","
        << r.source << "," << r.backend << "," << (r.fallback ? 1 : 0) << ","
        << Csv(r.next_to) << "," << r.decided_region << "," << r.target_region << "," << r.target_x_m << "," << r.target_y_m << ","
        << r.status << "," << r.rest_region << "," << r.rest_x_m << "," << r.rest_y_m << "," << r.preferred_region << "," << r.likert
        << "," << r.distance << "," << r.execution_likert << "," << r.execution_distance << "," << r.lighting << "," << r.latency_ms << "," << r.perception_ms << "," << r.memory_ms << ","
        << r.reasoning_ms << "," << Csv(r.failure) << "\n";
  }
  if (!jsonl || !csv) throw std::runtime_error("cannot write the decisions files in " + out.string());
}

std::string Fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

}  // namespace

nlohmann::json AblationOptions::ToJson() const {
  nlohmann::json c = nlohmann::json::array();
  for (auto cfg : configs) c.push_back(std::string(reasoning::AblationConfigName(cfg)));
  return {{"protocol", ProtocolName(protocol)}, {"commit_policy", pipeline::CommitPolicyName(commit_policy)},
          {"paper", {{"trials_per_user", paper.trials_per_user}, {"desk_objects", paper.desk_objects}, {"new_objects", paper.new_objects},
                     {"history_sessions", paper.history_sessions}, {"history_pool", paper.history_pool}, {"history_objects", paper.history_objects},
                     {"inferable_share", paper.inferable_share}, {"handover_share", paper.handover_share}}},
          {"sessions", {{"sessions", sessions.sessions}, {"pool_objects", sessions.pool_objects}, {"desk_objects", sessions.desk_objects},
                        {"new_objects", sessions.new_objects}}},
          {"configs", c}, {"users", users.string()}, {"episodes", episodes.string()}, {"seeds", seeds}, {"lighting", lighting},
          {"reasoner", reasoner.ToJson()}, {"perception", perception}, {"perception_models", perception_models.string()},
          {"onnx_files", {{"detector", onnx_files.detector.string()}, {"detector_classes", onnx_files.detector_classes.string()},
                          {"clip_image", onnx_files.clip_image.string()}, {"clip_text", onnx_files.clip_text.string()}}},
          {"depth_noise", depth_noise}, {"identity", identity}, {"identity_reference", identity_reference},
          {"identity_vote", {{"window", identity_setup.vote.window}, {"threshold", identity_setup.vote.threshold},
                             {"min_mean_confidence", identity_setup.vote.min_mean_confidence}}},
          {"identity_match", identity_setup.match ? nlohmann::json{{"metric", identity::MetricName(identity_setup.match->metric)},
                                                                    {"threshold", identity_setup.match->threshold}}
                                                  : nlohmann::json("the backend's")},
          {"identity_best_of", identity_setup.best_of ? nlohmann::json(*identity_setup.best_of) : nlohmann::json("the backend's")},
          {"identity_models", identity_setup.models_dir.string()},
          {"sface_files", {{"detector", identity_setup.sface.detector.string()}, {"recognizer", identity_setup.sface.recognizer.string()}}},
          {"executor", executor},
          {"out", out.string()}, {"quick", quick}, {"pictures", pictures}};
}

namespace {

// whether `path` is `folder` or lies inside it (after resolving links and "..")
bool IsInside(const std::filesystem::path& path, const std::filesystem::path& folder) {
  if (path.empty()) return false;
  std::error_code ec;
  const auto p = std::filesystem::weakly_canonical(std::filesystem::absolute(path), ec);
  const auto f = std::filesystem::weakly_canonical(std::filesystem::absolute(folder), ec);
  auto fi = f.begin(), pi = p.begin();
  for (; fi != f.end() && !fi->empty(); ++fi, ++pi) {
    if (pi == p.end() || *pi != *fi) return false;
  }
  return true;
}

}  // namespace

namespace {

// one config as run: its name in the results, the ablation config and the identity backend
struct Variant {
  reasoning::AblationConfig config;
  std::string name, identity;
};

std::vector<Variant> Variants(const AblationOptions& options) {
  std::vector<Variant> out;
  for (auto config : options.configs) {
    const std::string name(reasoning::AblationConfigName(config));
    out.push_back({config, name, config == reasoning::AblationConfig::kS3 ? options.identity : "oracle"});
    if (config == reasoning::AblationConfig::kS3 && options.identity_reference && options.identity != "oracle") {
      out.push_back({config, name + "_oracle_identity", "oracle"});
    }
  }
  return out;
}

}  // namespace

nlohmann::json RunAblation(const AblationOptions& options_in, const ProgressFn& progress) {
  AblationOptions options = options_in;
  if (options.users.empty()) options.users = DataRoot() / "scenes" / "users";
  if (options.episodes.empty()) options.episodes = DataRoot() / "scenes" / "episodes";
  if (options.quick) options.seeds = 1;
  if (options.seeds < 1) throw InputError("--seeds", "", "must be at least 1");
  if (options.out.empty()) throw InputError("--out", "", "a results folder is needed");
  // the results folder is replaced whole: nothing the run reads or keeps may live in it
  const std::pair<const char*, std::filesystem::path> inputs[] = {
      {"--users", options.users}, {"--episodes", options.episodes}, {"--llm-cache", options.reasoner.llm_cache},
      {"--replay", options.reasoner.replay_file}, {"--prompt-template", options.reasoner.prompt_template}};
  for (const auto& [flag, path] : inputs) {
    if (IsInside(path, options.out)) {
      throw InputError(flag, "", path.string() + " lies inside --out " + options.out.string() + ", which a run replaces whole; keep it elsewhere");
    }
  }
  const auto library = sim::ObjectLibrary::LoadDefault();
  const auto users = LoadUsers(options.users, options.json_limits);
  std::vector<EpisodeScript> episodes;
  if (options.protocol == Protocol::kPaper) {
    if (options.quick) options.paper.trials_per_user = 1;
  } else if (options.protocol == Protocol::kSessions) {
    if (options.quick) options.sessions.sessions = 2;
  } else {
    episodes = LoadEpisodes(options.episodes, users, library, options.json_limits);
    if (options.quick && episodes.size() > 3) episodes.resize(3);
  }
  // the generated protocols' episodes depend on the seed: built per seed below
  auto episodes_for_seed = [&](int seed) {
    if (options.protocol == Protocol::kPaper) return PaperTrials(users, library, options.paper, uint64_t(seed));
    if (options.protocol == Protocol::kSessions) return SessionEpisodes(users, library, options.sessions, uint64_t(seed));
    return episodes;
  };
  episodes = episodes_for_seed(0);
  std::vector<std::optional<std::string>> lightings;
  for (const auto& l : options.lighting) lightings.push_back(l);
  if (lightings.empty()) lightings.push_back(std::nullopt);
  for (const auto& e : episodes) {
    const auto manifest = sim::SceneManifest::Resolve(e.scene);
    for (const auto& l : options.lighting) {
      if (!manifest.lighting_presets.count(l)) {
        throw InputError("--lighting", "", "unknown preset '" + l + "' (valid: " + JoinNames(KeysOf(manifest.lighting_presets)) + ")");
      }
    }
  }
  // the policy under test, one per config: no cache or policy process carries one config's
  // evidence into another's (an exec policy's stderr goes to OUT/policy/CONFIG.stderr.log)
  auto make_policy = [&](const std::filesystem::path& stderr_log) {
    if (options.make_policy) return options.make_policy();
    reasoning::ReasonerOptions o = options.reasoner;
    o.policy.stderr_log = stderr_log;
    return reasoning::MakeReasoner(o);
  };
  // built once here: a bad backend (an exec command that does not start or handshake) fails early
  const std::string policy_backend(make_policy({})->name());
  if (options.perception != "oracle") {                       // ... and so do the others (the oracle
    perception::PerceptionSetup setup;                        // is built per run, with its truth)
    setup.models_dir = options.perception_models;
    setup.onnx = options.onnx_files;
    perception::MakePerception(options.perception, setup);
  }
  // identity matters where β is (S3): its backend, and the model its templates are made by
  std::string identity_model = "none (no S3)";
  if (std::find(options.configs.begin(), options.configs.end(), reasoning::AblationConfig::kS3) != options.configs.end()) {
    identity::IdentitySetup setup = options.identity_setup;
    setup.truth = [] { return std::optional<std::string>(); };
    identity_model = identity::MakeIdentifier(options.identity, setup)->model_id();
  }
  planning::MakeExecutor(options.executor);  // names an unknown executor before anything runs
  // everything is written into a staging sibling and swapped in at the end: a run that fails
  // leaves the previous results folder as it was
  StagedFolder staged(options.out, "run.json");
  const std::filesystem::path& out = staged.path();
  const std::string started = NowIso();
  const auto wall_start = std::chrono::steady_clock::now();

  std::vector<DecisionRow> rows;
  std::string renderer;
  nlohmann::json runs = nlohmann::json::array();
  std::map<std::string, int> phantoms;  // config -> decisions on perceived objects the desk did not hold
  std::map<std::string, int> extras;    // config -> decisions on an object already decided, or wrongly taken for new
  // the configs as run: S3 with the identity under test and, beside it, S3 with the oracle's
  const auto variants = Variants(options);
  const int total = int(variants.size() * size_t(options.seeds) * lightings.size() * episodes.size());
  int done = 0;
  std::map<std::string, int> face_frames;  // config -> face frames the identifier looked at
  // the arm's desk camera, calibrated once per scene (every run of the scene uses the same fit)
  std::map<std::string, planning::CalibrationResult> calibrations;
  nlohmann::json calibration_json = nlohmann::json::object();
  if (options.executor != "kinematic") {
    for (const auto& e : episodes) {
      if (calibrations.count(e.scene)) continue;
      calibrations[e.scene] = CalibrateDeskCamera(sim::SceneManifest::Resolve(e.scene), library, SubSeed(0, "calibration." + e.scene));
      calibration_json[e.scene] = calibrations[e.scene].ToJson();
    }
  }
  for (const auto& variant : variants) {
    const auto config = variant.config;
    const std::string& config_name = variant.name;
    std::filesystem::path policy_log;
    if (options.reasoner.backend == "exec" && !options.make_policy) {
      std::filesystem::create_directories(out / "policy");
      policy_log = out / "policy" / (config_name + ".stderr.log");
    }
    const auto reasoner = make_policy(policy_log);
    for (int seed = 0; seed < options.seeds; ++seed) {
      const auto seed_episodes = seed == 0 ? episodes : episodes_for_seed(seed);
      for (const auto& lighting : lightings) {
        for (const auto& e : seed_episodes) {
          RunOptions ro;
          ro.config = config;
          ro.seed = uint64_t(seed);
          ro.lighting = lighting;
          ro.perception = options.perception;
          ro.perception_models = options.perception_models;
          ro.onnx_files = options.onnx_files;
          ro.depth_noise = options.depth_noise;
          ro.identity = variant.identity;
          ro.identity_setup = options.identity_setup;
          ro.config_label = config_name;
          ro.executor = options.executor;
          if (auto c = calibrations.find(e.scene); c != calibrations.end()) ro.calibrated_desk_camera = c->second.world_T_camera;
          ro.commit_policy = options.commit_policy;
          if (options.protocol != Protocol::kTidy) {
            // the generated protocols' arranging is set-up, not under study: quick moves, and a short
            // watch after a decision (the user corrects or takes the object away)
            ro.new_only = true;
            ro.human_move_s = 0.25;
            ro.after_tidy_s = 1.0;
          }
          ro.store_dir = out / "stores" / config_name;
          if (options.pictures) ro.pictures_dir = out / "pictures" / config_name;
          auto result = RunEpisode(e, users, ro, *reasoner, library);
          runs.push_back({{"episode", e.name}, {"config", config_name}, {"seed", seed},
                          {"lighting", lighting.value_or(e.lighting)}, {"decisions", result.decisions.size()},
                          {"sim_time_s", result.sim_time_s}, {"wall_s", result.wall_s}, {"snapshots", result.snapshots_committed},
                          {"phantom_decisions", result.phantom_decisions}, {"extra_decisions", result.extra_decisions},
                          {"reused_looks", result.reused_looks}, {"face_frames", result.face_frames}});
          phantoms[config_name] += result.phantom_decisions;
          extras[config_name] += result.extra_decisions;
          face_frames[config_name] += result.face_frames;
          rows.insert(rows.end(), result.decisions.begin(), result.decisions.end());
          renderer = result.renderer;
          ++done;
          if (progress) progress(done, total, config_name + " " + e.name);
        }
      }
    }
  }

  // the tables: the policy's decisions beside the baselines' at the same points
  nlohmann::json summary = {{"protocol", ProtocolName(options.protocol)}, {"configs", nlohmann::json::object()}};
  Rows all_rows;
  for (const auto& r : rows) all_rows.push_back(&r);
  for (const auto& variant : variants) {
    const std::string& name = variant.name;
    const Rows mine = Where(all_rows, [&](const DecisionRow& r) { return r.config == name; });
    const Rows policy = Where(mine, [](const DecisionRow& r) { return r.policy == "policy"; });
    const Rows fresh = Where(policy, [](const DecisionRow& r) { return r.is_new; });
    const Rows reasoned = Where(policy, [](const DecisionRow& r) { return r.source == "reasoner"; });
    nlohmann::json c = Scores(fresh);
    c["all_decisions"] = Satisfaction(policy);
    // the baselines on the same new-object decisions, and the policy normalized between them
    for (const auto& b : reasoning::BaselineNames()) {
      c["baselines"][b] = BaselineScores(b, Where(mine, [&](const DecisionRow& r) { return r.policy == b && r.is_new; }));
    }
    for (const auto& b : reasoning::BaselineNames()) {
      c["baselines"][b]["normalized_score"] = Normalized(c["baselines"][b], c["baselines"]["oracle"], c["baselines"]["random"]);
    }
    c["normalized_score"] = Normalized(c, c["baselines"]["oracle"], c["baselines"]["random"]);
    // the same per user split (dev users for developing a policy, test users held apart)
    for (const char* split : {"dev", "test"}) {
      auto in_split = [&](const Rows& list) { return Where(list, [&](const DecisionRow& r) { return r.user_split == split; }); };
      const Rows split_fresh = in_split(fresh);
      if (split_fresh.empty()) continue;
      nlohmann::json sc = Scores(split_fresh);
      for (const auto& b : reasoning::BaselineNames()) {
        sc["baselines"][b] = BaselineScores(b, in_split(Where(mine, [&](const DecisionRow& r) { return r.policy == b && r.is_new; })));
      }
      for (const auto& b : reasoning::BaselineNames()) {
        sc["baselines"][b]["normalized_score"] = Normalized(sc["baselines"][b], sc["baselines"]["oracle"], sc["baselines"]["random"]);
      }
      sc["normalized_score"] = Normalized(sc, sc["baselines"]["oracle"], sc["baselines"]["random"]);
      c["by_split"][split] = sc;
    }
    // what the executor then achieved, rated where the object came to rest
    nlohmann::json statuses = nlohmann::json::object();
    int not_placed = 0, fallbacks = 0;
    nlohmann::json fallback_reasons = nlohmann::json::object();  // "exec: timeout" -> count
    std::map<std::string, std::pair<int, int>> by_category;  // placed, attempted
    std::vector<double> plan_ms, execution_wall_s;
    for (const auto* r : policy) {
      statuses[r->status] = statuses.value(r->status, 0) + 1;
      not_placed += !(r->status == "placed" || r->status == "already_in_place");
      fallbacks += r->fallback;
      if (r->fallback) {
        // the backend and the kind of failure: the reason up to its second ": "
        const size_t first = r->fallback_reason.find(": ");
        const size_t second = first == std::string::npos ? first : r->fallback_reason.find(": ", first + 2);
        const std::string kind = r->fallback_reason.substr(0, second);
        fallback_reasons[kind] = fallback_reasons.value(kind, 0) + 1;
      }
      // an attempt: the executor was asked (not: in place already, no free target, never perceived)
      if (r->status == "already_in_place" || r->status == "no_target" || r->status == "not_perceived") continue;
      auto& [placed, attempted] = by_category[library.Get(r->object).category];
      placed += r->status == "placed";
      ++attempted;
      plan_ms.push_back(r->plan_ms);
      execution_wall_s.push_back(r->execution_wall_s);
    }
    nlohmann::json categories = nlohmann::json::object();
    int placed_all = 0, attempted_all = 0;
    for (const auto& [category, counts] : by_category) {
      categories[category] = {{"placed", counts.first}, {"attempted", counts.second}, {"success_pct", 100.0 * counts.first / counts.second}};
      placed_all += counts.first, attempted_all += counts.second;
    }
    c["execution"] = {{"new_objects", Satisfaction(fresh, Rated::kExecution)}, {"all_decisions", Satisfaction(policy, Rated::kExecution)},
                      {"statuses", statuses}, {"not_placed", not_placed}, {"attempted", attempted_all},
                      {"success_pct", attempted_all ? 100.0 * placed_all / attempted_all : 0.0}, {"by_category", categories},
                      {"plan_ms_median", internal::Median(plan_ms)}, {"wall_s_median", internal::Median(execution_wall_s)}};
    // what perception cost: objects it never saw (rated 1) and decisions on things that were not there (not rated)
    c["perception"] = {{"backend", options.perception}, {"not_perceived", statuses.value("not_perceived", 0)},
                       {"phantom_decisions", phantoms[name]}, {"extra_decisions", extras[name]}};
    // who the decisions were made for: the seated user, someone else (the wrong user's history), or nobody confirmed
    int wrong_user = 0, unknown_user = 0;
    for (const auto* r : policy) {
      if (r->believed_user.empty()) ++unknown_user;
      else if (r->believed_user != r->user) ++wrong_user;
    }
    c["identity"] = {{"backend", variant.identity}, {"wrong_user_decisions", wrong_user}, {"unknown_user_decisions", unknown_user},
                     {"decisions", policy.size()}, {"face_frames", face_frames[name]}};
    c["latency_all"] = Latency(policy);
    c["latency_reasoner"] = Latency(reasoned);
    c["latency_new"] = Latency(fresh);
    c["fallbacks"] = fallbacks;
    c["fallback_reasons"] = fallback_reasons;
    std::map<std::string, Rows> by_lighting, by_user;
    for (const auto* r : policy) {
      by_lighting[r->lighting].push_back(r);
      by_user[r->user].push_back(r);
    }
    for (const auto& [l, list] : by_lighting) c["by_lighting"][l] = Satisfaction(list);
    // the learning curve of the sessions protocol: new-object satisfaction per session
    std::map<int, Rows> by_session;
    for (const auto* r : fresh) {
      if (r->session > 0) by_session[r->session].push_back(r);
    }
    for (const auto& [k, list] : by_session) c["by_session"][std::to_string(k)] = Satisfaction(list);
    for (const auto& [u, list] : by_user) c["by_user"][u] = Satisfaction(list);
    summary["configs"][name] = c;
  }
  // the gaps between consecutive configs, paired by decision point, over all users and per split
  for (size_t i = 1; i < options.configs.size(); ++i) {
    const std::string a(reasoning::AblationConfigName(options.configs[i - 1])), b(reasoning::AblationConfigName(options.configs[i]));
    auto fresh_of = [&](const std::string& config, const char* split) {
      return Where(all_rows, [&](const DecisionRow& r) {
        return r.config == config && r.policy == "policy" && r.is_new && (!split || r.user_split == split);
      });
    };
    nlohmann::json g = {{"all", PairedGap(fresh_of(a, nullptr), fresh_of(b, nullptr))}};
    for (const char* split : {"dev", "test"}) {
      const nlohmann::json s = PairedGap(fresh_of(a, split), fresh_of(b, split));
      if (s["n"].get<size_t>() > 0) g[split] = s;
    }
    summary["gaps"][b + "-" + a] = g;
  }
  // S3 with its identity against S3 with the oracle's, paired by decision point: what identity costs
  for (const auto& v : variants) {
    if (v.name == "S3" || v.config != reasoning::AblationConfig::kS3) continue;
    auto fresh_of = [&](const std::string& config) {
      return Where(all_rows, [&](const DecisionRow& r) { return r.config == config && r.policy == "policy" && r.is_new; });
    };
    summary["gaps"][v.name + "-S3"] = {{"all", PairedGap(fresh_of("S3"), fresh_of(v.name))}};
  }
  // the baselines of the first config's decision points (their strata are that config's)
  if (!options.configs.empty()) {
    summary["baselines"] = summary["configs"][std::string(reasoning::AblationConfigName(options.configs.front()))]["baselines"];
    summary["baselines_config"] = reasoning::AblationConfigName(options.configs.front());
  }
  summary["paper_reference"] = {{"S1", {{"satisfaction_pct", 53.79}, {"latency_s", 2.40}}},
                                {"S2", {{"satisfaction_pct", 88.27}, {"latency_s", 3.20}}},
                                {"S3", {{"satisfaction_pct", 91.35}, {"latency_s", 5.90}}}};
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  summary["episodes"] = episodes.size();
  summary["runs"] = total;
  summary["decisions"] = rows.size();
  summary["wall_s"] = wall_s;
  summary["backend"] = policy_backend;
  summary["executor"] = options.executor;
  std::map<std::string, int> users_per_split;
  for (const auto& [_, u] : users) ++users_per_split[u.split.empty() ? "none" : u.split];
  summary["users"] = users_per_split;

  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  nlohmann::json seeds = nlohmann::json::array();
  for (int s = 0; s < options.seeds; ++s) seeds.push_back(s);
  nlohmann::json episode_seeds = nlohmann::json::object();
  for (const auto& e : episodes) episode_seeds[e.name] = e.seed;
  const nlohmann::json run = {{"tool", "hitf"}, {"version", ToolVersion()}, {"git_revision", GitRevision()},
                              {"mujoco_version", sim::MujocoVersion()}, {"cpu", CpuModel()}, {"host", host},
                              {"seeds", seeds}, {"episode_seeds", episode_seeds},
                              {"backends", {{"reasoner", policy_backend}, {"perception", options.perception},
                                            {"identity", options.identity}, {"identity_model", identity_model},
                                            {"executor", options.executor},
                                            {"gl", renderer}}},
                              {"calibration", calibration_json},
                              {"config", options.ToJson()}, {"started", started}, {"finished", NowIso()}, {"wall_s", wall_s},
                              {"runs", runs}};
  sim::WriteTextFile(out / "run.json", JsonText(run, 2) + "\n");
  WriteDecisions(out, rows);
  sim::WriteTextFile(out / "summary.json", JsonText(summary, 2) + "\n");
  sim::WriteTextFile(out / "summary.md", SummaryMarkdown(summary));
  staged.Commit();
  return summary;
}

std::string SummaryMarkdown(const nlohmann::json& summary) {
  std::ostringstream md;
  auto sat = [](const nlohmann::json& s) {
    if (!s.is_object() || s.value("n", 0) == 0) return std::string("-");
    return Fixed(s["satisfaction_pct"].get<double>(), 1) + " ± " + Fixed(s["ci95_pct"].get<double>(), 1) + " % (n=" +
           std::to_string(s["n"].get<int>()) + ")";
  };
  auto norm = [](const nlohmann::json& v) { return v.is_number() ? Fixed(v.get<double>(), 2) : std::string("-"); };
  auto at = [](const nlohmann::json& j, std::initializer_list<const char*> path) {
    const nlohmann::json* p = &j;
    for (const char* k : path) {
      if (!p->is_object() || !p->contains(k)) return nlohmann::json();
      p = &(*p)[k];
    }
    return *p;
  };
  const std::string protocol = summary.value("protocol", "tidy");
  const auto& paper = summary.contains("paper_reference") ? summary["paper_reference"] : nlohmann::json::object();
  md << "Protocol `" << protocol << "`. Satisfaction rates the region each decision names (Likert 5/4/2/1 by grid distance to the "
        "user's region, as %); new objects only. Normalized = (policy - random) / (oracle - random), with random's analytic "
        "value. CIs treat decisions as independent (they cluster by trial and user, so the true spread is wider).\n\n";
  md << "| config | satisfaction, new objects | inferable | not inferable | normalized | paper (GPT-4o, real desk) | "
        "executed: rated where it rests | decision latency median / p95 |\n|---|---|---|---|---|---|---|---|\n";
  for (const auto& [name, c] : summary["configs"].items()) {
    const auto& l = c["latency_all"];
    md << "| " << name << " | " << sat(c["new_objects"]) << " | " << sat(at(c, {"by_stratum", "inferable"})) << " | "
       << sat(at(c, {"by_stratum", "not_inferable"})) << " | " << norm(c["normalized_score"]) << " | "
       << (paper.contains(name) ? Fixed(paper[name]["satisfaction_pct"].get<double>(), 2) + " %" : std::string("-")) << " | "
       << sat(at(c, {"execution", "new_objects"})) << " | " << Fixed(l.value("median_ms", 0.0), 2) << " / "
       << Fixed(l.value("p95_ms", 0.0), 2) << " ms |\n";
  }
  if (summary.contains("baselines")) {
    for (const auto& [b, s] : summary["baselines"].items()) {
      md << "| baseline `" << b << "` | " << sat(s["new_objects"]) << " | " << sat(at(s, {"by_stratum", "inferable"})) << " | "
         << sat(at(s, {"by_stratum", "not_inferable"})) << " | " << norm(at(s, {"normalized_score"})) << " | "
         << (b == "random" && s.contains("analytic_pct") ? "analytic " + Fixed(s["analytic_pct"].get<double>(), 1) + " %" : std::string("-"))
         << " | - | - |\n";
    }
    md << "\nBaselines are asked at the same decision points as " << summary.value("baselines_config", std::string("the first config"))
       << " (the strata are that config's); `random` is the mean over its " << kRandomDraws << " draws at each point.\n";
  }
  // dev and test users apart
  bool splits = false;
  for (const auto& [name, c] : summary["configs"].items()) splits = splits || c.contains("by_split");
  if (splits) {
    md << "\n| config | split | satisfaction, new objects | inferable | not inferable | oracle | random | majority | normalized |\n"
          "|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& [name, c] : summary["configs"].items()) {
      if (!c.contains("by_split")) continue;
      for (const auto& [split, sc] : c["by_split"].items()) {
        md << "| " << name << " | " << split << " | " << sat(sc["new_objects"]) << " | " << sat(at(sc, {"by_stratum", "inferable"}))
           << " | " << sat(at(sc, {"by_stratum", "not_inferable"})) << " | " << sat(at(sc, {"baselines", "oracle", "new_objects"}))
           << " | " << sat(at(sc, {"baselines", "random", "new_objects"})) << " | " << sat(at(sc, {"baselines", "majority", "new_objects"}))
           << " | " << norm(sc["normalized_score"]) << " |\n";
      }
    }
  }
  if (summary.contains("gaps")) {
    md << "\nGaps between configs on the same new-object decision points (paired; points of satisfaction, 95 % CI):\n\n"
          "| gap | all users | dev | test |\n|---|---|---|---|\n";
    auto gap = [](const nlohmann::json& g) -> std::string {
      if (!g.is_object() || g.value("n", 0) == 0) return "–";
      const std::string ci = g["ci95_pct"].is_number() ? " ± " + Fixed(g["ci95_pct"].get<double>(), 1) : " (no CI: one point)";
      return (g["gap_pct"].get<double>() >= 0 ? "+" : "") + Fixed(g["gap_pct"].get<double>(), 1) + ci +
             (g["beyond_ci"].get<bool>() ? " (beyond the CI)" : g["ci95_pct"].is_number() ? " (within the CI)" : "") +
             " (n=" + std::to_string(g["n"].get<int>()) + ")";
    };
    for (const auto& [name, g] : summary["gaps"].items()) {
      md << "| " << name << " | " << gap(g["all"]) << " | " << gap(g.value("dev", nlohmann::json())) << " | "
         << gap(g.value("test", nlohmann::json())) << " |\n";
    }
  }
  bool curve = false;
  for (const auto& [name, c] : summary["configs"].items()) curve = curve || c.contains("by_session");
  if (curve) {
    size_t sessions = 0;
    for (const auto& [name, c] : summary["configs"].items()) {
      if (!c.contains("by_session")) continue;
      for (const auto& [k, _] : c["by_session"].items()) sessions = std::max(sessions, size_t(std::stoul(k)));
    }
    md << "\nLearning curve: satisfaction on new objects per session.\n\n| config |";
    for (size_t k = 1; k <= sessions; ++k) md << " " << k << " |";
    md << "\n|---|";
    for (size_t k = 1; k <= sessions; ++k) md << "---|";
    md << "\n";
    for (const auto& [name, c] : summary["configs"].items()) {
      md << "| " << name << " |";
      for (size_t k = 1; k <= sessions; ++k) {
        const auto s = at(c, {"by_session", std::to_string(k).c_str()});
        md << " " << (s.is_object() && s.value("n", 0) ? Fixed(s["satisfaction_pct"].get<double>(), 1) : std::string("-")) << " |";
      }
      md << "\n";
    }
  }
  // what the executor achieved, apart from what was decided
  md << "\nExecution (executor `" << summary.value("executor", std::string("?"))
     << "`): placements attempted and placed; the decision scores above do not depend on it.\n\n"
     << "| config | attempted | placed | plan ms (median) | execution s (median, wall) | other outcomes |\n|---|---|---|---|---|---|\n";
  std::set<std::string> categories;
  for (const auto& [name, c] : summary["configs"].items()) {
    const auto e = at(c, {"execution"});
    if (!e.is_object() || !e.contains("attempted")) continue;
    std::string others;
    for (const auto& [status, n] : e["statuses"].items()) {
      if (status == "placed") continue;
      others += (others.empty() ? "" : ", ") + status + " " + n.dump();
    }
    md << "| " << name << " | " << e["attempted"].dump() << " | " << Fixed(e["success_pct"].get<double>(), 1) << " % | "
       << Fixed(e["plan_ms_median"].get<double>(), 1) << " | " << Fixed(e["wall_s_median"].get<double>(), 2) << " | " << others << " |\n";
    for (const auto& [category, _] : e["by_category"].items()) categories.insert(category);
  }
  if (!categories.empty()) {
    md << "\n| category |";
    for (const auto& [name, _] : summary["configs"].items()) md << " " << name << " |";
    md << "\n|---|";
    for (size_t i = 0; i < summary["configs"].size(); ++i) md << "---|";
    md << "\n";
    for (const auto& category : categories) {
      md << "| " << category << " |";
      for (const auto& [name, c] : summary["configs"].items()) {
        const auto k = at(c, {"execution", "by_category", category.c_str()});
        md << " " << (k.is_object() ? k["placed"].dump() + "/" + k["attempted"].dump() : std::string("-")) << " |";
      }
      md << "\n";
    }
  }
  if (protocol == "tidy") {
    md << "\n| config | satisfaction, all tidy decisions | executed, all tidy decisions | not placed |\n|---|---|---|---|\n";
    for (const auto& [name, c] : summary["configs"].items()) {
      md << "| " << name << " | " << sat(c["all_decisions"]) << " | " << sat(at(c, {"execution", "all_decisions"})) << " | "
         << at(c, {"execution", "not_placed"}).dump() << " |\n";
    }
  }
  std::set<std::string> lightings;
  for (const auto& [name, c] : summary["configs"].items()) {
    if (c.contains("by_lighting")) {
      for (const auto& [light, _] : c["by_lighting"].items()) lightings.insert(light);
    }
  }
  if (lightings.size() > 1) {
    md << "\n| config |";
    for (const auto& l : lightings) md << " " << l << " (all decisions) |";
    md << "\n|---|";
    for (size_t i = 0; i < lightings.size(); ++i) md << "---|";
    md << "\n";
    for (const auto& [name, c] : summary["configs"].items()) {
      md << "| " << name << " |";
      for (const auto& l : lightings) md << " " << sat(at(c, {"by_lighting", l.c_str()})) << " |";
      md << "\n";
    }
  }
  std::string perception_line;
  for (const auto& [config, c] : summary["configs"].items()) {
    if (!c.contains("perception")) continue;
    const auto& p = c["perception"];
    perception_line += " " + config + " (" + p.value("backend", std::string()) + "): " + std::to_string(p.value("not_perceived", 0)) +
                       " objects not perceived (rated 1), " + std::to_string(p.value("phantom_decisions", 0)) + " phantom and " +
                       std::to_string(p.value("extra_decisions", 0)) + " extra decisions (not rated);";
  }
  if (!perception_line.empty()) md << "\nPerception:" << perception_line << "\n";
  std::string identity_line;
  for (const auto& [config, c] : summary["configs"].items()) {
    if (!c.contains("identity")) continue;
    const auto& id = c["identity"];
    identity_line += " " + config + " (" + id.value("backend", std::string()) + "): " + std::to_string(id.value("wrong_user_decisions", 0)) +
                     " of " + std::to_string(id.value("decisions", 0)) + " decisions for the wrong user's history, " +
                     std::to_string(id.value("unknown_user_decisions", 0)) + " for nobody confirmed, " +
                     std::to_string(id.value("face_frames", 0)) + " face frames;";
  }
  if (!identity_line.empty()) md << "\nIdentity:" << identity_line << "\n";
  // where the policy under test failed and the embedded reasoner decided instead
  std::string fallback_line;
  for (const auto& [config, c] : summary["configs"].items()) {
    if (c.value("fallbacks", 0) == 0) continue;
    fallback_line += " " + config + " " + std::to_string(c.value("fallbacks", 0)) + " of " + std::to_string(at(c, {"identity", "decisions"}).get<int>()) + " (";
    std::string kinds;
    const nlohmann::json reasons = c.value("fallback_reasons", nlohmann::json::object());
    for (const auto& [kind, n] : reasons.items()) kinds += (kinds.empty() ? "" : ", ") + kind + " " + n.dump();
    fallback_line += kinds + ");";
  }
  if (!fallback_line.empty()) md << "\nFallbacks (the policy failed and the embedded reasoner decided; rated as made):" << fallback_line << "\n";
  md << "\n" << summary.value("runs", 0) << " episode runs, " << summary.value("decisions", 0) << " decisions (baselines included), "
     << "reasoner backend " << summary.value("backend", "") << ", " << Fixed(summary.value("wall_s", 0.0), 1) << " s wall clock.\n";
  return md.str();
}

}  // namespace hitf::harness
