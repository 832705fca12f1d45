// The ablation: every config x seed x lighting x episode, the results folder and the tables.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

#include "harness/harness.h"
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

// satisfaction % with a 95 % confidence interval (normal approximation), and the share of 4-5
nlohmann::json Satisfaction(const std::vector<const DecisionRow*>& rows) {
  if (rows.empty()) return {{"n", 0}};
  double sum = 0, sum2 = 0;
  int high = 0;
  for (const auto* r : rows) {
    sum += r->likert;
    sum2 += r->likert * r->likert;
    high += r->likert >= 4;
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

nlohmann::json Latency(const std::vector<const DecisionRow*>& rows) {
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

void WriteDecisions(const std::filesystem::path& out, const std::vector<DecisionRow>& rows) {
  std::ofstream jsonl(out / "decisions.jsonl"), csv(out / "decisions.csv");
  csv << "episode,seed,step,config,user,believed_user,object,is_new,source,backend,fallback,next_to,decided_region,target_region,"
         "target_x_m,target_y_m,status,rest_region,rest_x_m,rest_y_m,preferred_region,likert,distance,lighting,latency_ms,"
         "perception_ms,memory_ms,reasoning_ms,failure\n";
  for (const auto& r : rows) {
    jsonl << r.ToJson().dump() << "\n";
    csv << Csv(r.episode) << "," << r.seed << "," << r.step << "," << r.config << "," << Csv(r.user) << "," << Csv(r.believed_user) << ","
        << Csv(r.object) << "," << (r.is_new ? 1 : 0) << "," << r.source << "," << r.backend << "," << (r.fallback ? 1 : 0) << ","
        << Csv(r.next_to) << "," << r.decided_region << "," << r.target_region << "," << r.target_x_m << "," << r.target_y_m << ","
        << r.status << "," << r.rest_region << "," << r.rest_x_m << "," << r.rest_y_m << "," << r.preferred_region << "," << r.likert
        << "," << r.distance << "," << r.lighting << "," << r.latency_ms << "," << r.perception_ms << "," << r.memory_ms << ","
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
  return {{"configs", c}, {"users", users.string()}, {"episodes", episodes.string()}, {"seeds", seeds}, {"lighting", lighting},
          {"reasoner", reasoner.ToJson()}, {"perception", perception}, {"identity", identity}, {"executor", executor},
          {"out", out.string()}, {"quick", quick}, {"pictures", pictures}};
}

nlohmann::json RunAblation(const AblationOptions& options_in, const ProgressFn& progress) {
  AblationOptions options = options_in;
  if (options.users.empty()) options.users = DataRoot() / "scenes" / "users";
  if (options.episodes.empty()) options.episodes = DataRoot() / "scenes" / "episodes";
  if (options.quick) options.seeds = 1;
  if (options.seeds < 1) throw InputError("--seeds", "", "must be at least 1");
  if (options.out.empty()) throw InputError("--out", "", "a results folder is needed");
  const auto library = sim::ObjectLibrary::LoadDefault();
  const auto users = LoadUsers(options.users);
  auto episodes = LoadEpisodes(options.episodes, users, library);
  if (options.quick && episodes.size() > 3) episodes.resize(3);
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
  // a reasoner per run: its caches never carry one config's evidence into another's
  auto reasoner = reasoning::MakeReasoner(options.reasoner);  // fails early on a bad backend
  std::filesystem::create_directories(options.out);
  const std::string started = NowIso();
  const auto wall_start = std::chrono::steady_clock::now();

  std::vector<DecisionRow> rows;
  std::string renderer;
  nlohmann::json runs = nlohmann::json::array();
  const int total = int(options.configs.size() * size_t(options.seeds) * lightings.size() * episodes.size());
  int done = 0;
  for (auto config : options.configs) {
    for (int seed = 0; seed < options.seeds; ++seed) {
      for (const auto& lighting : lightings) {
        for (const auto& e : episodes) {
          RunOptions ro;
          ro.config = config;
          ro.seed = uint64_t(seed);
          ro.lighting = lighting;
          ro.perception = options.perception;
          ro.identity = options.identity;
          ro.executor = options.executor;
          ro.store_dir = options.out / "stores" / std::string(reasoning::AblationConfigName(config));
          if (options.pictures) ro.pictures_dir = options.out / "pictures" / std::string(reasoning::AblationConfigName(config));
          reasoner = reasoning::MakeReasoner(options.reasoner);
          auto result = RunEpisode(e, users, ro, *reasoner, library);
          runs.push_back({{"episode", e.name}, {"config", reasoning::AblationConfigName(config)}, {"seed", seed},
                          {"lighting", lighting.value_or(e.lighting)}, {"decisions", result.decisions.size()},
                          {"sim_time_s", result.sim_time_s}, {"wall_s", result.wall_s}, {"snapshots", result.snapshots_committed}});
          rows.insert(rows.end(), result.decisions.begin(), result.decisions.end());
          renderer = result.renderer;
          ++done;
          if (progress) progress(done, total, std::string(reasoning::AblationConfigName(config)) + " " + e.name);
        }
      }
    }
  }

  // the tables
  nlohmann::json summary = {{"configs", nlohmann::json::object()}};
  for (auto config : options.configs) {
    const std::string name(reasoning::AblationConfigName(config));
    std::vector<const DecisionRow*> all, fresh, reasoned;
    std::map<std::string, std::vector<const DecisionRow*>> by_lighting, by_user;
    int fallbacks = 0, failures = 0;
    for (const auto& r : rows) {
      if (r.config != name) continue;
      all.push_back(&r);
      if (r.is_new) fresh.push_back(&r);
      if (r.source == "reasoner") reasoned.push_back(&r);
      by_lighting[r.lighting].push_back(&r);
      by_user[r.user].push_back(&r);
      fallbacks += r.fallback;
      failures += !(r.status == "placed" || r.status == "already_in_place");
    }
    nlohmann::json c = {{"all_decisions", Satisfaction(all)}, {"new_object_decisions", Satisfaction(fresh)},
                        {"latency_all", Latency(all)}, {"latency_reasoner", Latency(reasoned)}, {"latency_new", Latency(fresh)},
                        {"fallbacks", fallbacks}, {"not_placed", failures}};
    for (const auto& [l, list] : by_lighting) c["by_lighting"][l] = Satisfaction(list);
    for (const auto& [u, list] : by_user) c["by_user"][u] = Satisfaction(list);
    summary["configs"][name] = c;
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  summary["episodes"] = episodes.size();
  summary["runs"] = total;
  summary["decisions"] = rows.size();
  summary["wall_s"] = wall_s;
  summary["backend"] = options.reasoner.backend;

  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  nlohmann::json seeds = nlohmann::json::array();
  for (int s = 0; s < options.seeds; ++s) seeds.push_back(s);
  nlohmann::json episode_seeds = nlohmann::json::object();
  for (const auto& e : episodes) episode_seeds[e.name] = e.seed;
  const nlohmann::json run = {{"tool", "hitf"}, {"version", ToolVersion()}, {"git_revision", GitRevision()},
                              {"mujoco_version", sim::MujocoVersion()}, {"cpu", CpuModel()}, {"host", host},
                              {"seeds", seeds}, {"episode_seeds", episode_seeds},
                              {"backends", {{"reasoner", options.reasoner.backend}, {"perception", options.perception},
                                            {"identity", options.identity}, {"executor", options.executor},
                                            {"gl", renderer}}},
                              {"config", options.ToJson()}, {"started", started}, {"finished", NowIso()}, {"wall_s", wall_s},
                              {"runs", runs}};
  sim::WriteTextFile(options.out / "run.json", run.dump(2) + "\n");
  WriteDecisions(options.out, rows);
  sim::WriteTextFile(options.out / "summary.json", summary.dump(2) + "\n");
  sim::WriteTextFile(options.out / "summary.md", SummaryMarkdown(summary));
  return summary;
}

std::string SummaryMarkdown(const nlohmann::json& summary) {
  std::ostringstream md;
  md << "| config | satisfaction, new objects | satisfaction, all tidy decisions | 4-5 ratings (all) | decision latency median / p95 | "
        "split: perception / memory / reasoning (median) |\n|---|---|---|---|---|---|\n";
  auto sat = [](const nlohmann::json& s) {
    if (s.value("n", 0) == 0) return std::string("-");
    return Fixed(s["satisfaction_pct"].get<double>(), 1) + " ± " + Fixed(s["ci95_pct"].get<double>(), 1) + " % (n=" +
           std::to_string(s["n"].get<int>()) + ")";
  };
  std::set<std::string> lightings;
  for (const auto& [name, c] : summary["configs"].items()) {
    const auto& l = c["latency_all"];
    md << "| " << name << " | " << sat(c["new_object_decisions"]) << " | " << sat(c["all_decisions"]) << " | "
       << (c["all_decisions"].value("n", 0) ? Fixed(c["all_decisions"]["share_4_5_pct"].get<double>(), 1) + " %" : "-") << " | "
       << Fixed(l["median_ms"].get<double>(), 2) << " / " << Fixed(l["p95_ms"].get<double>(), 2) << " ms | "
       << Fixed(l["perception_median_ms"].get<double>(), 2) << " / " << Fixed(l["memory_median_ms"].get<double>(), 3) << " / "
       << Fixed(l["reasoning_median_ms"].get<double>(), 3) << " ms |\n";
    if (c.contains("by_lighting")) {
      for (const auto& [light, _] : c["by_lighting"].items()) lightings.insert(light);
    }
  }
  if (!lightings.empty()) {
    md << "\n| config |";
    for (const auto& l : lightings) md << " " << l << " (all decisions) |";
    md << "\n|---|";
    for (size_t i = 0; i < lightings.size(); ++i) md << "---|";
    md << "\n";
    for (const auto& [name, c] : summary["configs"].items()) {
      md << "| " << name << " |";
      for (const auto& l : lightings) md << " " << (c.contains("by_lighting") && c["by_lighting"].contains(l) ? sat(c["by_lighting"][l]) : "-") << " |";
      md << "\n";
    }
  }
  md << "\n" << summary.value("runs", 0) << " episode runs, " << summary.value("decisions", 0) << " decisions, reasoner backend "
     << summary.value("backend", "") << ", " << Fixed(summary.value("wall_s", 0.0), 1) << " s wall clock.\n";
  return md.str();
}

}  // namespace hitf::harness
