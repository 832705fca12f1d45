// Comparing two results folders of one grid: paired differences with clustered intervals, sign-flip
// p-values and the runs a claim needs.
#include "harness/compare.h"

#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "harness/internal/results_folder.h"
#include "harness/report.h"

namespace hitf::harness {
namespace {

namespace fs = std::filesystem;
using internal::ResultsFolder;

// the grid of runs a folder holds: (config, episode, seed, lighting)
std::set<std::tuple<std::string, std::string, long long, std::string>> GridOf(const ResultsFolder& f) {
  std::set<std::tuple<std::string, std::string, long long, std::string>> grid;
  for (const auto& r : f.run["runs"]) {
    grid.insert({r.value("config", ""), r.value("episode", ""), r.value("seed", 0LL), r.value("lighting", "")});
  }
  return grid;
}

// the same protocol, configs, users and runs, or an InputError saying what differs
void CheckComparable(const ResultsFolder& a, const ResultsFolder& b) {
  const std::string file = (b.dir / "run.json").string();
  const nlohmann::json& ia = a.run["summary_inputs"];
  const nlohmann::json& ib = b.run["summary_inputs"];
  for (const char* field : {"protocol", "configs", "users_per_split", "episodes"}) {
    if (ia.value(field, nlohmann::json()) != ib.value(field, nlohmann::json())) {
      throw InputError(file, std::string("summary_inputs.") + field,
                       ib.value(field, nlohmann::json()).dump() + " differs from " + a.dir.string() + "'s " + ia.value(field, nlohmann::json()).dump() +
                           ": the folders are not of one grid");
    }
  }
  std::vector<std::string> names_a, names_b;
  for (const auto& v : ia.value("variants", nlohmann::json::array())) names_a.push_back(v.value("name", ""));
  for (const auto& v : ib.value("variants", nlohmann::json::array())) names_b.push_back(v.value("name", ""));
  if (names_a != names_b) {
    throw InputError(file, "summary_inputs.variants", "the configs as run differ from " + a.dir.string() + "'s: the folders are not of one grid");
  }
  if (GridOf(a) != GridOf(b)) {
    throw InputError(file, "runs", "another grid of runs (config, episode, seed, lighting) than " + a.dir.string() + "'s");
  }
}

using PointKey = std::string;

PointKey KeyOf(const DecisionRow& r) {
  return r.config + "|" + r.episode + "|" + std::to_string(r.seed) + "|" + r.lighting + "|" + std::to_string(r.session) + "|" +
         std::to_string(r.step) + "|" + r.object;
}

// the policy's new-object decision points of a folder, each once
std::map<PointKey, const DecisionRow*> PointsOf(const ResultsFolder& f) {
  std::map<PointKey, const DecisionRow*> points;
  for (const auto& r : f.rows) {
    if (r.policy != "policy" || !r.is_new) continue;
    if (!points.emplace(KeyOf(r), &r).second) {
      throw InputError((f.dir / "decisions.jsonl").string(), "", "the decision point " + KeyOf(r) + " is held twice: it cannot be paired");
    }
  }
  return points;
}

// the pairs (A's row, B's row) of every point, or an InputError naming a point only one side has
std::vector<std::pair<const DecisionRow*, const DecisionRow*>> Pair(const ResultsFolder& a, const ResultsFolder& b) {
  const auto pa = PointsOf(a), pb = PointsOf(b);
  std::vector<std::pair<const DecisionRow*, const DecisionRow*>> pairs;
  for (const auto& [key, row] : pa) {
    const auto it = pb.find(key);
    if (it == pb.end()) {
      throw InputError((b.dir / "decisions.jsonl").string(), "", "has no decision at " + a.dir.string() + "'s point " + key +
                                                                     " (config|episode|seed|lighting|session|step|object)");
    }
    if (it->second->user != row->user) {
      throw InputError((b.dir / "decisions.jsonl").string(), "user", "the point " + key + " is " + it->second->user + "'s here and " +
                                                                         row->user + "'s in " + a.dir.string());
    }
    pairs.push_back({row, it->second});
  }
  if (pb.size() != pa.size()) {
    for (const auto& [key, row] : pb) {
      if (!pa.count(key)) throw InputError((a.dir / "decisions.jsonl").string(), "", "has no decision at " + b.dir.string() + "'s point " + key);
    }
  }
  if (pairs.empty()) throw InputError(a.dir.string(), "decisions.jsonl", "holds no new-object decisions of the policy to compare");
  return pairs;
}

ComparedGap GapLine(const std::string& config, const std::string& split, const std::string& measure,
                    const std::vector<std::pair<const DecisionRow*, const DecisionRow*>>& pairs, const CompareOptions& options) {
  ComparedGap line{config, split, measure, 0, 0, {}};
  std::vector<double> differences;
  stats::ClusteredSample clustered;
  double sum_a = 0, sum_b = 0;
  for (const auto& [ra, rb] : pairs) {
    const double la = measure == "desk" ? ra->execution_likert : ra->likert;
    const double lb = measure == "desk" ? rb->execution_likert : rb->likert;
    sum_a += 100 * la / 5, sum_b += 100 * lb / 5;
    differences.push_back(100 * (lb - la) / 5);
    clustered.Add(differences.back(), ra->user, TrialOf(*ra));
  }
  line.a_pct = sum_a / double(pairs.size());
  line.b_pct = sum_b / double(pairs.size());
  line.gap = GapOf(differences, clustered);
  line.gap.runs_needed = stats::EstimateRunsNeeded(clustered, options.detect_pct, options.alpha, options.power);
  return line;
}

std::string Fixed(double v, int digits) { return FormatFixed(v, digits); }

}  // namespace

Comparison CompareResults(const fs::path& a_dir, const fs::path& b_dir, const CompareOptions& options) {
  if (!(options.detect_pct > 0)) throw InputError("--detect", "", "the difference to detect must be above 0 points");
  if (!(options.alpha > 0 && options.alpha < 1)) throw InputError("--alpha", "", "must lie in (0, 1)");
  if (!(options.power > 0 && options.power < 1)) throw InputError("--power", "", "must lie in (0, 1)");
  const ResultsFolder a = internal::ReadResultsFolder(a_dir, options.limits);
  const ResultsFolder b = internal::ReadResultsFolder(b_dir, options.limits);
  CheckComparable(a, b);
  const auto pairs = Pair(a, b);
  Comparison c;
  c.a = a_dir.string(), c.b = b_dir.string();
  c.protocol = a.run["summary_inputs"].value("protocol", "");
  c.options = options;
  c.points = pairs.size();
  for (const auto& v : a.run["summary_inputs"]["variants"]) {
    const std::string config = v.value("name", "");
    for (const char* split : {"all", "dev", "test"}) {
      std::vector<std::pair<const DecisionRow*, const DecisionRow*>> mine;
      for (const auto& p : pairs) {
        if (p.first->config == config && (std::string(split) == "all" || p.first->user_split == split)) mine.push_back(p);
      }
      if (mine.empty()) continue;
      for (const char* measure : {"decision", "desk"}) c.gaps.push_back(GapLine(config, split, measure, mine, options));
    }
  }
  return c;
}

nlohmann::json Comparison::ToJson() const {
  nlohmann::json lines = nlohmann::json::array();
  for (const auto& g : gaps) {
    lines.push_back({{"config", g.config}, {"split", g.split}, {"measure", g.measure}, {"a_pct", g.a_pct}, {"b_pct", g.b_pct},
                     {"difference", g.gap.ToJson()}});
  }
  return {{"kind", "hitf comparison"}, {"a", a}, {"b", b}, {"protocol", protocol}, {"points", points},
          {"options", {{"detect_pct", options.detect_pct}, {"alpha", options.alpha}, {"power", options.power}}},
          {"intervals", IntervalsJson()}, {"gaps", lines}};
}

std::string Comparison::Markdown() const {
  std::ostringstream md;
  md << "B - A, in points of satisfaction, on " << points << " paired new-object decision points (A: `" << a << "`, B: `" << b
     << "`, protocol `" << protocol << "`). Decision: the region decided; desk: where the object came to rest. [low, high]: the clustered 95 % CI "
     << "(users, then their trials, resampled); ±: the independent one; p: sign-flip permutation over users. Trials per user for "
     << Fixed(options.detect_pct, 1) << " points: what a difference of that size needs to be found with power " << Fixed(options.power, 2)
     << " at " << Fixed(options.alpha, 2) << " (two-sided), from the variance seen here.\n\n"
     << "| config | split | measure | A | B | B - A [clustered CI] | ± independent | p | users | trials per user for "
     << Fixed(options.detect_pct, 1) << " points |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& g : gaps) {
    const GapSummary& d = g.gap;
    const std::string clustered = d.ci95_clustered_low_pct && d.ci95_clustered_high_pct
                                      ? " [" + Fixed(*d.ci95_clustered_low_pct, 1) + ", " + Fixed(*d.ci95_clustered_high_pct, 1) + "]"
                                      : "";
    md << "| " << g.config << " | " << g.split << " | " << g.measure << " | " << Fixed(g.a_pct, 1) << " | " << Fixed(g.b_pct, 1) << " | "
       << (d.gap_pct >= 0 ? "+" : "") << Fixed(d.gap_pct, 1) << clustered << (d.beyond_clustered_ci ? " *" : "") << " | "
       << (d.ci95_pct ? Fixed(*d.ci95_pct, 1) : std::string("-")) << " | " << PValueText(d.p_value) << " | " << d.users << " | "
       << RunsNeededText(d.runs_needed) << " |\n";
  }
  md << "\n*: the clustered interval excludes 0.\n";
  return md.str();
}

}  // namespace hitf::harness
