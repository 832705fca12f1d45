// The ablation: every config x seed x lighting x episode, the results folder and the tables.
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdlib>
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

/// A results folder's files (run.json, the decisions, summary.json and .md), then the folder in place.
void WriteResults(StagedFolder& staged, const nlohmann::json& run, const std::vector<DecisionRow>& rows, const nlohmann::json& summary);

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
          {"out", out.string()}, {"quick", quick}, {"pictures", pictures}, {"video", video}};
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

/// What the tables are computed from besides the rows and runs, settled by the options; run.json
/// keeps it ("summary_inputs") so that hitf merge computes the same tables from shards.
struct SummaryInputs {
  std::string protocol, perception, executor, backend;
  std::vector<std::string> configs;  // the ablation configs, in order (their gaps are consecutive)
  std::vector<Variant> variants;     // the configs as run
  std::map<std::string, int> users_per_split;
  size_t episodes = 0, grid_runs = 0;

  nlohmann::json ToJson() const {
    nlohmann::json v = nlohmann::json::array();
    for (const auto& x : variants) v.push_back({{"name", x.name}, {"config", reasoning::AblationConfigName(x.config)}, {"identity", x.identity}});
    return {{"protocol", protocol}, {"perception", perception}, {"executor", executor}, {"backend", backend}, {"configs", configs},
            {"variants", v}, {"users_per_split", users_per_split}, {"episodes", episodes}, {"grid_runs", grid_runs}};
  }
  static SummaryInputs FromJson(const nlohmann::json& j, const std::string& file) {
    JsonReader r(j, file, "summary_inputs");
    if (!j.is_object()) r.Fail("", "must be an object (is this a results folder of hitf ablation?)");
    SummaryInputs in;
    in.protocol = r.String("protocol");
    in.perception = r.String("perception");
    in.executor = r.String("executor");
    in.backend = r.String("backend");
    for (const auto& c : r.Child("configs").value()) in.configs.push_back(c.get<std::string>());
    for (size_t i = 0; i < r.Child("variants").value().size(); ++i) {
      const auto v = r.Child("variants").Element(i);
      in.variants.push_back({reasoning::ParseAblationConfig(v.String("config")), v.String("name"), v.String("identity")});
    }
    for (const auto& [k, n] : r.Child("users_per_split").value().items()) in.users_per_split[k] = n.get<int>();
    in.episodes = size_t(r.Integer("episodes"));
    in.grid_runs = size_t(r.Integer("grid_runs"));
    return in;
  }
};

/// The tables: the policy's decisions beside the baselines' at the same points, per config, split,
/// stratum, lighting, user and session; the execution; the gaps between configs. `rows` and `runs`
/// in grid order.
nlohmann::json Summarize(const SummaryInputs& in, const std::vector<DecisionRow>& rows, const nlohmann::json& runs,
                         const sim::ObjectLibrary& library) {
  // the tables: the policy's decisions beside the baselines' at the same points
  nlohmann::json summary = {{"protocol", in.protocol}, {"configs", nlohmann::json::object()}};
  // what perception and identity cost, per config, from the runs
  std::map<std::string, int> phantoms, extras, face_frames;
  for (const auto& r : runs) {
    const std::string config = r.at("config");
    phantoms[config] += r.value("phantom_decisions", 0);
    extras[config] += r.value("extra_decisions", 0);
    face_frames[config] += r.value("face_frames", 0);
  }
  Rows all_rows;
  for (const auto& r : rows) all_rows.push_back(&r);
  for (const auto& variant : in.variants) {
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
    c["perception"] = {{"backend", in.perception}, {"not_perceived", statuses.value("not_perceived", 0)},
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
  for (size_t i = 1; i < in.configs.size(); ++i) {
    const std::string& a = in.configs[i - 1];
    const std::string& b = in.configs[i];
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
  for (const auto& v : in.variants) {
    if (v.name == "S3" || v.config != reasoning::AblationConfig::kS3) continue;
    auto fresh_of = [&](const std::string& config) {
      return Where(all_rows, [&](const DecisionRow& r) { return r.config == config && r.policy == "policy" && r.is_new; });
    };
    summary["gaps"][v.name + "-S3"] = {{"all", PairedGap(fresh_of("S3"), fresh_of(v.name))}};
  }
  // the baselines of the first config's decision points (their strata are that config's)
  if (!in.configs.empty() && summary["configs"].contains(in.configs.front())) {
    summary["baselines"] = summary["configs"][in.configs.front()]["baselines"];
    summary["baselines_config"] = in.configs.front();
  }
  summary["paper_reference"] = {{"S1", {{"satisfaction_pct", 53.79}, {"latency_s", 2.40}}},
                                {"S2", {{"satisfaction_pct", 88.27}, {"latency_s", 3.20}}},
                                {"S3", {{"satisfaction_pct", 91.35}, {"latency_s", 5.90}}}};
  summary["episodes"] = in.episodes;
  summary["runs"] = runs.size();
  summary["grid_runs"] = in.grid_runs;
  summary["complete"] = runs.size() == in.grid_runs;
  summary["decisions"] = rows.size();
  summary["backend"] = in.backend;
  summary["executor"] = in.executor;
  summary["users"] = in.users_per_split;
  return summary;
}

}  // namespace

void CheckAblationOutput(const AblationOptions& options) {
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
  StagedFolder::CheckReplaceable(options.out, "run.json");
}

nlohmann::json RunAblation(const AblationOptions& options_in, const AblationProgressFn& progress) {
  AblationOptions options = options_in;
  if (options.users.empty()) options.users = DataRoot() / "scenes" / "users";
  if (options.episodes.empty()) options.episodes = DataRoot() / "scenes" / "episodes";
  if (options.quick) options.seeds = 1;
  CheckAblationOutput(options);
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
  // the policy under test: a built-in backend afresh for every run, so that no cache carries one
  // run's queries into another's and a run decides the same in any shard, worker or order (the
  // embedded reasoner numbers the features it meets in the order it meets them, and breaks ties
  // by those numbers); an exec policy or a caller's callable once per config, a process being
  // costly to start (its stderr goes to OUT/policy/CONFIG.stderr.log)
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
  // the configs as run: S3 with the identity under test and, beside it, S3 with the oracle's
  const auto variants = Variants(options);
  // the grid, in order: config x seed x lighting x episode (the generated protocols' episodes per seed)
  struct GridRun {
    size_t variant, episode;
    int seed;
    size_t lighting;
  };
  std::vector<std::vector<EpisodeScript>> per_seed = {episodes};
  for (int seed = 1; seed < options.seeds; ++seed) per_seed.push_back(episodes_for_seed(seed));
  std::vector<GridRun> grid;
  for (size_t v = 0; v < variants.size(); ++v) {
    for (int seed = 0; seed < options.seeds; ++seed) {
      for (size_t l = 0; l < lightings.size(); ++l) {
        for (size_t e = 0; e < per_seed[size_t(seed)].size(); ++e) grid.push_back({v, e, seed, l});
      }
    }
  }
  std::vector<size_t> selected;  // this shard's runs, as grid indices
  for (size_t i = 0; i < grid.size(); ++i) {
    if (options.shard.Selects(i)) selected.push_back(i);
  }
  const int total = int(selected.size());
  int done = 0;
  // the arm's desk camera, calibrated once per scene the runs use (every run of a scene, in every
  // shard, uses the same fit: its seed is the scene's)
  std::map<std::string, planning::CalibrationResult> calibrations;
  nlohmann::json calibration_json = nlohmann::json::object();
  if (options.executor != "kinematic") {
    for (size_t i : selected) {
      const auto& e = per_seed[size_t(grid[i].seed)][grid[i].episode];
      if (calibrations.count(e.scene)) continue;
      calibrations[e.scene] = CalibrateDeskCamera(sim::SceneManifest::Resolve(e.scene), library, SubSeed(0, "calibration." + e.scene));
      calibration_json[e.scene] = calibrations[e.scene].ToJson();
    }
  }
  // the policy under test: one per config (built when the config's first run comes)
  std::unique_ptr<reasoning::Reasoner> reasoner;
  size_t reasoner_variant = variants.size();
  const bool policy_per_config = options.make_policy || options.reasoner.backend == "exec";
  std::unique_ptr<sim::Renderer> gl_between_runs;  // one GL context for all of this process's runs
  for (size_t i : selected) {
    const GridRun& g = grid[i];
    const Variant& variant = variants[g.variant];
    const std::string& config_name = variant.name;
    const int seed = g.seed;
    const auto& lighting = lightings[g.lighting];
    const EpisodeScript& e = per_seed[size_t(seed)][g.episode];
    if (reasoner_variant != g.variant || !policy_per_config) {
      std::filesystem::path policy_log;
      if (options.reasoner.backend == "exec" && !options.make_policy) {
        std::filesystem::create_directories(out / "policy");
        policy_log = out / "policy" / (config_name + ".stderr.log");
      }
      reasoner.reset();  // the last config's policy process ends before the next one starts
      reasoner = make_policy(policy_log);
      reasoner_variant = g.variant;
    }
    RunOptions ro;
    ro.config = variant.config;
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
    if (options.video) ro.video_dir = out / "videos" / config_name;
    auto result = RunEpisode(e, users, ro, *reasoner, library, &gl_between_runs);
    runs.push_back({{"index", i}, {"episode", e.name}, {"config", config_name}, {"seed", seed},
                    {"lighting", lighting.value_or(e.lighting)}, {"decisions", result.decisions.size()},
                    {"sim_time_s", result.sim_time_s}, {"wall_s", result.wall_s}, {"snapshots", result.snapshots_committed},
                    {"phantom_decisions", result.phantom_decisions}, {"extra_decisions", result.extra_decisions},
                    {"reused_looks", result.reused_looks}, {"face_frames", result.face_frames}});
    rows.insert(rows.end(), result.decisions.begin(), result.decisions.end());
    renderer = result.renderer;
    ++done;
    if (progress) progress({done, total, rows.size(), config_name + " " + e.name});
  }
  reasoner.reset();

  SummaryInputs tables;
  tables.protocol = ProtocolName(options.protocol);
  tables.perception = options.perception;
  tables.executor = options.executor;
  tables.backend = policy_backend;
  for (auto c : options.configs) tables.configs.emplace_back(reasoning::AblationConfigName(c));
  tables.variants = variants;
  for (const auto& [_, u] : users) ++tables.users_per_split[u.split.empty() ? "none" : u.split];
  tables.episodes = episodes.size();
  tables.grid_runs = grid.size();
  const nlohmann::json summary_inputs = tables.ToJson();
  nlohmann::json summary = Summarize(tables, rows, runs, library);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  summary["wall_s"] = wall_s;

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
                              {"shard", options.shard.Text()}, {"summary_inputs", summary_inputs}, {"runs", runs}};
  WriteResults(staged, run, rows, summary);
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
     << "reasoner backend " << summary.value("backend", "") << ", " << Fixed(summary.value("wall_s", 0.0), 1) << " s wall clock"
     << (summary.value("shards", 0) > 1 ? " (the longest of " + std::to_string(summary.value("shards", 0)) + " shards)" : std::string()) << ".\n";
  if (!summary.value("complete", true)) {
    md << "\nA part of the grid: " << summary.value("runs", 0) << " of its " << summary.value("grid_runs", 0)
       << " runs (`hitf merge` combines the shards' folders into the whole).\n";
  }
  return md.str();
}

}  // namespace hitf::harness

namespace hitf::harness {

ShardSpec ParseShard(std::string_view text, const std::string& field) {
  auto number = [&](std::string_view digits, const std::string& what) {
    int v = 0;
    const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
    if (ec != std::errc() || ptr != digits.data() + digits.size() || digits.empty()) {
      throw InputError(field, "", "'" + std::string(text) + "': " + what + " must be a whole number");
    }
    return v;
  };
  auto env = [&](const char* name) -> std::optional<std::string> {
    const char* v = std::getenv(name);
    if (!v || !*v) return std::nullopt;
    return std::string(v);
  };
  ShardSpec s;
  const size_t slash = text.find('/');
  const std::string_view head = text.substr(0, slash);
  if (head == "env") {
    int count = 0;
    if (slash != std::string_view::npos) count = number(text.substr(slash + 1), "N");
    if (const auto id = env("SLURM_ARRAY_TASK_ID")) {
      const int min = env("SLURM_ARRAY_TASK_MIN") ? number(*env("SLURM_ARRAY_TASK_MIN"), "$SLURM_ARRAY_TASK_MIN") : 0;
      s.index = number(*id, "$SLURM_ARRAY_TASK_ID") - min + 1;
      if (!count) {
        const auto n = env("SLURM_ARRAY_TASK_COUNT");
        if (!n) throw InputError(field, "SLURM_ARRAY_TASK_COUNT", "is not set; give the count as --shard env/N");
        count = number(*n, "$SLURM_ARRAY_TASK_COUNT");
      }
    } else if (const auto index = env("JOB_COMPLETION_INDEX")) {
      s.index = number(*index, "$JOB_COMPLETION_INDEX") + 1;
      if (!count) throw InputError(field, "JOB_COMPLETION_INDEX", "a Kubernetes Indexed Job gives no count; use --shard env/N with N its completions");
    } else {
      throw InputError(field, "", "'env' reads SLURM_ARRAY_TASK_ID (a Slurm array) or JOB_COMPLETION_INDEX (a Kubernetes Indexed Job); neither is set");
    }
    s.count = count;
  } else {
    if (slash == std::string_view::npos) throw InputError(field, "", "'" + std::string(text) + "' is not K/N, env or env/N");
    s.index = number(head, "K");
    s.count = number(text.substr(slash + 1), "N");
  }
  if (s.count < 1 || s.count > 100000 || s.index < 1 || s.index > s.count) {
    throw InputError(field, "", "shard " + s.Text() + " is out of range (1 <= K <= N <= 100000)");
  }
  return s;
}

nlohmann::json MergeAblation(const std::vector<std::filesystem::path>& folders, const std::filesystem::path& out_path, const MergeOptions& options) {
  const JsonLimits& limits = options.limits;
  namespace fs = std::filesystem;
  if (folders.empty()) throw InputError("hitf merge", "", "no folders to merge");
  struct Part {
    fs::path dir;
    nlohmann::json run;
    std::vector<DecisionRow> rows;
  };
  std::vector<Part> parts;
  std::set<std::string> seen;
  for (const auto& f : folders) {
    if (!fs::is_directory(f)) throw InputError(f.string(), "", "not a folder");
    if (IsInside(out_path, f) || IsInside(f, out_path)) {
      throw InputError(f.string(), "", "and --out " + out_path.string() + " lie inside one another; the merged folder replaces --out whole");
    }
    if (!seen.insert(fs::weakly_canonical(f).string()).second) throw InputError(f.string(), "", "is named twice");
    const fs::path run_file = f / "run.json";
    if (!fs::exists(run_file)) throw InputError(f.string(), "run.json", "missing: not a results folder of hitf ablation");
    Part p{f, ReadJsonFile(run_file, limits), {}};
    if (!p.run.is_object() || !p.run.contains("summary_inputs") || !p.run.contains("runs")) {
      throw InputError(run_file.string(), "summary_inputs", "missing: made by an older hitf, or not by hitf ablation");
    }
    ForEachJsonLine(f / "decisions.jsonl", "decisions file", [&](const nlohmann::json& j, const std::string& where) {
      p.rows.push_back(DecisionRow::FromJson(j, where));
    }, limits);
    parts.push_back(std::move(p));
  }
  // one grid: the same tables' inputs, the same options (but the folder) and the same code
  auto options_of = [](nlohmann::json config) {
    config.erase("out");
    return config;
  };
  const Part& first = parts.front();
  for (const auto& p : parts) {
    const std::string file = (p.dir / "run.json").string();
    if (p.run["summary_inputs"] != first.run["summary_inputs"]) {
      throw InputError(file, "summary_inputs", "differs from " + first.dir.string() + "'s: the folders are not shards of one grid");
    }
    if (options_of(p.run.value("config", nlohmann::json())) != options_of(first.run.value("config", nlohmann::json()))) {
      throw InputError(file, "config", "the runs were made with other options than " + first.dir.string() + "'s");
    }
    if (p.run.value("git_revision", "") != first.run.value("git_revision", "")) {
      throw InputError(file, "git_revision", "made by other code (" + p.run.value("git_revision", "") + ") than " + first.dir.string() + " (" +
                                                 first.run.value("git_revision", "") + ")");
    }
  }
  const SummaryInputs inputs = SummaryInputs::FromJson(first.run["summary_inputs"], (first.dir / "run.json").string());
  // every run once, in grid order, with its rows
  struct Held {
    size_t part;
    nlohmann::json entry;
    std::vector<DecisionRow> rows;
  };
  std::map<size_t, Held> by_index;
  for (size_t k = 0; k < parts.size(); ++k) {
    const std::string file = (parts[k].dir / "run.json").string();
    size_t next_row = 0;
    for (const auto& entry : parts[k].run["runs"]) {
      if (!entry.contains("index") || !entry["index"].is_number_unsigned()) throw InputError(file, "runs[].index", "missing: made by an older hitf");
      const size_t index = entry["index"].get<size_t>();
      const size_t n = entry.value("decisions", size_t(0));
      if (index >= inputs.grid_runs) throw InputError(file, "runs[].index", std::to_string(index) + " lies outside the grid");
      if (next_row + n > parts[k].rows.size()) throw InputError((parts[k].dir / "decisions.jsonl").string(), "", "holds fewer decisions than run.json counts");
      if (auto it = by_index.find(index); it != by_index.end()) {
        throw InputError(file, "runs", "run " + std::to_string(index) + " (" + entry.value("config", "") + " " + entry.value("episode", "") +
                                           ") is also in " + parts[it->second.part].dir.string());
      }
      Held h{k, entry, {parts[k].rows.begin() + long(next_row), parts[k].rows.begin() + long(next_row + n)}};
      next_row += n;
      by_index.emplace(index, std::move(h));
    }
    if (next_row != parts[k].rows.size()) throw InputError((parts[k].dir / "decisions.jsonl").string(), "", "holds more decisions than run.json counts");
  }
  std::vector<DecisionRow> rows;
  nlohmann::json runs = nlohmann::json::array();
  for (auto& [index, h] : by_index) {
    runs.push_back(h.entry);
    rows.insert(rows.end(), std::make_move_iterator(h.rows.begin()), std::make_move_iterator(h.rows.end()));
  }

  StagedFolder staged(out_path, "run.json");
  const fs::path& out = staged.path();
  // the stores, pictures, videos and policy logs beside the results (the logs named by their shard)
  nlohmann::json shards = nlohmann::json::array(), calibration = nlohmann::json::object();
  double wall_s = 0;
  std::string started, finished;
  for (size_t k = 0; k < parts.size(); ++k) {
    const Part& p = parts[k];
    for (const char* sub : {"stores", "pictures", "videos"}) {
      if (fs::is_directory(p.dir / sub)) fs::copy(p.dir / sub, out / sub, fs::copy_options::recursive);
    }
    const std::string shard = p.run.value("shard", "1/1");
    if (fs::is_directory(p.dir / "policy")) {
      fs::create_directories(out / "policy");
      for (const auto& log : fs::directory_iterator(p.dir / "policy")) {
        std::string tag = shard == "merged" ? "part-" + std::to_string(k + 1) : "shard-" + shard;
        std::replace(tag.begin(), tag.end(), '/', '-');
        fs::copy_file(log.path(), out / "policy" / (log.path().stem().stem().string() + "." + tag + ".stderr.log"));
      }
    }
    const nlohmann::json fits = p.run.value("calibration", nlohmann::json::object());
    for (const auto& [scene, c] : fits.items()) calibration[scene] = c;
    wall_s = std::max(wall_s, p.run.value("wall_s", 0.0));
    const std::string s = p.run.value("started", ""), f = p.run.value("finished", "");
    if (started.empty() || s < started) started = s;
    if (f > finished) finished = f;
    shards.push_back({{"folder", p.dir.string()}, {"shard", shard}, {"runs", p.run["runs"].size()}, {"host", p.run.value("host", "")},
                      {"wall_s", p.run.value("wall_s", 0.0)}});
  }
  nlohmann::json run = first.run;
  run["runs"] = runs;
  run["calibration"] = calibration;
  run["started"] = started;
  run["finished"] = finished;
  if (options.wall_s) wall_s = *options.wall_s;
  run["wall_s"] = wall_s;  // by default the longest shard's: shards run side by side
  run["shard"] = "merged";
  run["merged_from"] = shards;
  run["config"]["out"] = out_path.string();
  nlohmann::json summary = Summarize(inputs, rows, runs, sim::ObjectLibrary::LoadDefault());
  summary["wall_s"] = wall_s;
  summary["shards"] = parts.size();
  WriteResults(staged, run, rows, summary);
  return summary;
}

}  // namespace hitf::harness

namespace hitf::harness {
namespace {

void WriteResults(StagedFolder& staged, const nlohmann::json& run, const std::vector<DecisionRow>& rows, const nlohmann::json& summary) {
  const std::filesystem::path& out = staged.path();
  sim::WriteTextFile(out / "run.json", JsonText(run, 2) + "\n");
  WriteDecisions(out, rows);
  sim::WriteTextFile(out / "summary.json", JsonText(summary, 2) + "\n");
  sim::WriteTextFile(out / "summary.md", SummaryMarkdown(summary));
  staged.Commit();
}

}  // namespace
}  // namespace hitf::harness
