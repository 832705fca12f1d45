// The ablation's tables: from decision rows to the typed Summary, and the Summary as summary.json.
#include "harness/summary.h"
#include "harness/internal/study_util.h"

#include <cmath>
#include <functional>

#include "common/common.h"
#include "harness/rater.h"
#include "stats/clustered.h"
#include "stats/stats.h"

namespace hitf::harness {
namespace {

using Rows = std::vector<const DecisionRow*>;

// the clustered 95 % interval of the mean of value(row) over `rows`
stats::ClusteredInterval ClusteredMean(const Rows& rows, const std::function<double(const DecisionRow&)>& value) {
  stats::ClusteredSample sample;
  for (const auto* r : rows) sample.Add(value(*r), r->user, TrialOf(*r));
  return stats::BootstrapMean(sample, kSummaryBootstrap);
}

nlohmann::json OptionalNumber(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }

// [low, high], or null when there is no interval
nlohmann::json IntervalJson(const std::optional<double>& low, const std::optional<double>& high) {
  return low && high ? nlohmann::json::array({*low, *high}) : nlohmann::json(nullptr);
}

Rows Where(const Rows& rows, const std::function<bool(const DecisionRow&)>& keep) {
  Rows out;
  for (const auto* r : rows) {
    if (keep(*r)) out.push_back(r);
  }
  return out;
}

// which rating a satisfaction figure is of
enum class Rated {
  kDecision,   // the region the decision names
  kExecution,  // where the object came to rest
  kDraws,      // the random baseline: the mean over its draws at each point (share of 4-5: first draws)
};

Satisfaction SatisfactionOf(const Rows& rows, Rated rated = Rated::kDecision) {
  Satisfaction s;
  if (rows.empty()) return s;
  std::vector<double> likerts;
  stats::ClusteredSample clustered;
  int high = 0;
  for (const auto* r : rows) {
    likerts.push_back(rated == Rated::kExecution ? r->execution_likert : rated == Rated::kDraws ? r->draws_mean_likert : r->likert);
    clustered.Add(100 * likerts.back() / 5, r->user, TrialOf(*r));
    high += (rated == Rated::kExecution ? r->execution_likert : r->likert) >= 4;
  }
  const stats::MeanEstimate e = stats::EstimateMean(likerts);
  s.n = rows.size();
  s.pct = 100 * e.mean / 5;
  s.ci95_pct = 100 * e.ci95_half / 5;
  const stats::ClusteredInterval c = stats::BootstrapMean(clustered, kSummaryBootstrap);
  s.ci95_clustered_low_pct = c.low;
  s.ci95_clustered_high_pct = c.high;
  s.share_4_5_pct = 100.0 * high / double(rows.size());
  s.mean_likert = e.mean;
  return s;
}

Scores ScoresOf(const Rows& fresh, Rated rated = Rated::kDecision) {
  Scores s;
  s.new_objects = SatisfactionOf(fresh, rated);
  for (const char* stratum : {"inferable", "not_inferable"}) {
    s.by_stratum[stratum] = SatisfactionOf(Where(fresh, [&](const DecisionRow& r) { return r.stratum == stratum; }), rated);
  }
  return s;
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

// (policy - random) / (oracle - random) on new-object satisfaction, with random's analytic value
// (its expectation on these decisions, free of the draw's noise); none when undefined
std::optional<double> Normalized(const Scores& policy, const std::map<std::string, BaselineSummary>& baselines) {
  const auto& oracle = baselines.at("oracle");
  const auto& random = baselines.at("random");
  if (!policy.new_objects.n || !oracle.scores.new_objects.n || !random.scores.new_objects.n || !random.analytic_pct) return std::nullopt;
  const double p = policy.new_objects.pct, o = oracle.scores.new_objects.pct, r = *random.analytic_pct;
  if (o - r < 1e-9) return std::nullopt;
  return (p - r) / (o - r);
}

// the baselines' scores on `points` (every baseline's new-object rows), each normalized
std::map<std::string, BaselineSummary> BaselinesOf(const Rows& points) {
  std::map<std::string, BaselineSummary> out;
  for (const auto& b : reasoning::BaselineNames()) {
    const Rows mine = Where(points, [&](const DecisionRow& r) { return r.policy == b; });
    BaselineSummary& s = out[b];
    if (b == "random") {
      s.scores = ScoresOf(mine, Rated::kDraws);
      s.analytic_pct = AnalyticRandomPct(mine);
      s.draws_per_decision = kRandomDraws;
    } else {
      s.scores = ScoresOf(mine);
    }
  }
  for (auto& [_, s] : out) s.normalized_score = Normalized(s.scores, out);
  return out;
}

LatencySummary LatencyOf(const Rows& rows) {
  std::vector<double> total, perception, memory, reasoning;
  for (const auto* r : rows) {
    total.push_back(r->latency_ms);
    perception.push_back(r->perception_ms);
    memory.push_back(r->memory_ms);
    reasoning.push_back(r->reasoning_ms);
  }
  return {rows.size(), stats::Median(total), stats::Quantile(total, 0.95), stats::Median(perception), stats::Median(memory),
          stats::Median(reasoning)};
}

// the desk beside the decision on the same rows, with their paired gap
DeskVersusDecision DeskVersusDecisionOf(const Rows& rows) {
  DeskVersusDecision d;
  d.decision = SatisfactionOf(rows, Rated::kDecision);
  d.desk = SatisfactionOf(rows, Rated::kExecution);
  std::vector<double> gaps;
  for (const auto* r : rows) gaps.push_back(100.0 * (r->execution_likert - r->likert) / 5);
  const stats::PairedDifference gap = stats::EstimatePairedDifference(gaps);
  d.n = gap.n;
  d.gap_pct = gap.mean;
  d.gap_ci95_pct = gap.ci95_half;
  const stats::ClusteredInterval c = ClusteredMean(rows, [](const DecisionRow& r) { return 100.0 * (r.execution_likert - r.likert) / 5; });
  d.gap_ci95_clustered_low_pct = c.low;
  d.gap_ci95_clustered_high_pct = c.high;
  return d;
}

// what the executor achieved with the policy's decisions
ExecutionSummary ExecutionOf(const Rows& policy, const Rows& fresh, const sim::ObjectLibrary& library) {
  ExecutionSummary e;
  e.new_objects = SatisfactionOf(fresh, Rated::kExecution);
  e.all_decisions = SatisfactionOf(policy, Rated::kExecution);
  e.desk_vs_decision = DeskVersusDecisionOf(fresh);
  for (const char* split : {"dev", "test"}) {
    const Rows rows = Where(fresh, [&](const DecisionRow& r) { return r.user_split == split; });
    if (!rows.empty()) e.by_split[split] = DeskVersusDecisionOf(rows);
  }
  std::vector<double> plan_ms, wall_s;
  int placed_all = 0;
  for (const auto* r : policy) {
    const bool placed = r->status == DecisionOutcome::kPlaced;
    ++e.statuses[std::string(DecisionOutcomeName(r->status))];
    e.not_placed += !(placed || r->status == DecisionOutcome::kAlreadyInPlace);
    e.made_room += r->made_room > 0;
    e.outside_region += !r->target_region.empty() && r->target_region != r->decided_region && r->status != DecisionOutcome::kAlreadyInPlace;
    if (!IsAttempt(r->status)) continue;
    e.confirmed += r->confirmed;
    e.retried += r->retried;
    auto& category = e.by_category[library.Get(r->object).category];
    category.placed += placed;
    ++category.attempted;
    placed_all += placed;
    ++e.attempted;
    plan_ms.push_back(r->plan_ms);
    wall_s.push_back(r->execution_wall_s);
  }
  e.success_pct = e.attempted ? 100.0 * placed_all / e.attempted : 0.0;
  e.plan_ms_median = stats::Median(plan_ms);
  e.wall_s_median = stats::Median(wall_s);
  return e;
}

// who the decisions were made for, and where the policy failed over to the embedded reasoner
void CountIdentityAndFallbacks(const Rows& policy, ConfigSummary& c) {
  for (const auto* r : policy) {
    if (r->believed_user.empty()) ++c.unknown_user_decisions;
    else if (r->believed_user != r->user) ++c.wrong_user_decisions;
    if (!r->fallback) continue;
    ++c.fallbacks;
    // the backend and the kind of failure: the reason up to its second ": "
    const size_t first = r->fallback_reason.find(": ");
    const size_t second = first == std::string::npos ? first : r->fallback_reason.find(": ", first + 2);
    ++c.fallback_reasons[r->fallback_reason.substr(0, second)];
  }
  c.decisions = int(policy.size());
}

// per run counts (phantom and extra decisions, face frames) summed per config
struct RunCounts {
  std::map<std::string, int> phantoms, extras, face_frames, stranger_writes;
  std::map<std::string, IdentityWindows> windows;
  std::map<std::string, StageClock> stages;
  std::map<std::string, double> wall_s;
};

RunCounts CountRuns(const nlohmann::json& runs) {
  RunCounts c;
  for (const auto& r : runs) {
    const std::string config = r.at("config");
    c.phantoms[config] += r.value("phantom_decisions", 0);
    c.extras[config] += r.value("extra_decisions", 0);
    c.face_frames[config] += r.value("face_frames", 0);
    c.stranger_writes[config] += r.value("stranger_writes", 0);
    c.windows[config] += IdentityWindows::FromJson(r.value("identity_windows", nlohmann::json::object()));
    c.stages[config] += StageClock::FromJson(r.value("stages_s", nlohmann::json::object()));
    c.wall_s[config] += r.value("wall_s", 0.0);
  }
  return c;
}

ConfigSummary SummarizeConfig(const SummaryInputs& in, const Variant& variant, const Rows& all_rows, const RunCounts& counts,
                              const sim::ObjectLibrary& library) {
  const std::string& name = variant.name;
  const Rows mine = Where(all_rows, [&](const DecisionRow& r) { return r.config == name; });
  const Rows policy = Where(mine, [](const DecisionRow& r) { return r.policy == "policy"; });
  const Rows fresh = Where(policy, [](const DecisionRow& r) { return r.is_new; });
  const Rows baseline_points = Where(mine, [](const DecisionRow& r) { return r.policy != "policy" && r.is_new; });
  ConfigSummary c;
  c.scores = ScoresOf(fresh);
  c.all_decisions = SatisfactionOf(policy);
  c.baselines = BaselinesOf(baseline_points);
  c.normalized_score = Normalized(c.scores, c.baselines);
  // the same per user split (dev users for developing a policy, test users held apart)
  for (const char* split : {"dev", "test"}) {
    auto in_split = [&](const Rows& list) { return Where(list, [&](const DecisionRow& r) { return r.user_split == split; }); };
    const Rows split_fresh = in_split(fresh);
    if (split_fresh.empty()) continue;
    SplitSummary& s = c.by_split[split];
    s.scores = ScoresOf(split_fresh);
    s.baselines = BaselinesOf(in_split(baseline_points));
    s.normalized_score = Normalized(s.scores, s.baselines);
  }
  c.execution = ExecutionOf(policy, fresh, library);
  c.perception_backend = in.perception;
  c.not_perceived = c.execution.statuses.count("not_perceived") ? c.execution.statuses.at("not_perceived") : 0;
  c.phantom_decisions = counts.phantoms.count(name) ? counts.phantoms.at(name) : 0;
  c.extra_decisions = counts.extras.count(name) ? counts.extras.at(name) : 0;
  c.identity_backend = variant.identity;
  c.face_frames = counts.face_frames.count(name) ? counts.face_frames.at(name) : 0;
  c.stranger_writes = counts.stranger_writes.count(name) ? counts.stranger_writes.at(name) : 0;
  if (counts.windows.count(name)) c.identity_windows = counts.windows.at(name);
  if (counts.stages.count(name)) c.stages = counts.stages.at(name);
  c.run_wall_s = counts.wall_s.count(name) ? counts.wall_s.at(name) : 0;
  CountIdentityAndFallbacks(policy, c);
  c.latency_all = LatencyOf(policy);
  c.latency_reasoner = LatencyOf(Where(policy, [](const DecisionRow& r) { return r.source == "reasoner"; }));
  c.latency_new = LatencyOf(fresh);
  std::map<std::string, Rows> by_lighting, by_user;
  std::map<int, Rows> by_session;
  for (const auto* r : policy) {
    by_lighting[r->lighting].push_back(r);
    by_user[r->user].push_back(r);
    if (r->is_new && r->session > 0) by_session[r->session].push_back(r);
  }
  for (const auto& [l, list] : by_lighting) c.by_lighting[l] = SatisfactionOf(list);
  for (const auto& [u, list] : by_user) c.by_user[u] = SatisfactionOf(list);
  for (const auto& [k, list] : by_session) c.by_session[k] = SatisfactionOf(list);
  return c;
}

}  // namespace

std::string TrialOf(const DecisionRow& r) { return r.episode + "|" + std::to_string(r.seed) + "|" + r.lighting; }

GapSummary GapOf(const std::vector<double>& differences, const stats::ClusteredSample& clustered) {
  const stats::PairedDifference d = stats::EstimatePairedDifference(differences);
  GapSummary g;
  g.n = d.n;
  g.users = clustered.clusters();
  g.gap_pct = d.mean;
  g.ci95_pct = d.ci95_half;
  g.beyond_ci = d.beyond_ci;
  const stats::ClusteredInterval c = stats::BootstrapMean(clustered, kSummaryBootstrap);
  g.ci95_clustered_low_pct = c.low;
  g.ci95_clustered_high_pct = c.high;
  g.beyond_clustered_ci = c.ExcludesZero();
  g.p_value = stats::SignFlipPValue(clustered, kSummaryBootstrap.seed);
  g.runs_needed = stats::EstimateRunsNeeded(clustered, kSizedGapPct);
  return g;
}

namespace {

// the paired gap between two configs on the same new-object decision points (same episode, seed,
// lighting, session, step and object); a point seen twice on either side cannot be paired and is
// left out
GapSummary PairedGap(const Rows& from, const Rows& to) {
  auto key = [](const DecisionRow* r) {
    return r->episode + "|" + std::to_string(r->seed) + "|" + r->lighting + "|" + std::to_string(r->session) + "|" +
           std::to_string(r->step) + "|" + r->object;
  };
  std::map<std::string, std::pair<const DecisionRow*, int>> before, after;  // key -> (row, times seen)
  for (const auto* r : from) {
    auto& b = before[key(r)];
    b = {r, b.second + 1};
  }
  for (const auto* r : to) {
    auto& a = after[key(r)];
    a = {r, a.second + 1};
  }
  std::vector<double> differences;
  stats::ClusteredSample clustered;
  for (const auto& [k, a] : after) {
    if (auto it = before.find(k); it != before.end() && it->second.second == 1 && a.second == 1) {
      differences.push_back(100.0 * (a.first->likert - it->second.first->likert) / 5);
      clustered.Add(differences.back(), a.first->user, TrialOf(*a.first));
    }
  }
  return GapOf(differences, clustered);
}

// the gaps between consecutive configs over all users and per split, and S3 with its identity
// against S3 with the oracle's (what identity costs)
std::map<std::string, GapRow> GapsOf(const SummaryInputs& in, const Rows& all_rows) {
  auto fresh_of = [&](const std::string& config, const char* split) {
    return Where(all_rows, [&](const DecisionRow& r) {
      return r.config == config && r.policy == "policy" && r.is_new && (!split || r.user_split == split);
    });
  };
  std::map<std::string, GapRow> gaps;
  for (size_t i = 1; i < in.configs.size(); ++i) {
    const std::string& a = in.configs[i - 1];
    const std::string& b = in.configs[i];
    GapRow& g = gaps[b + "-" + a];
    g.all = PairedGap(fresh_of(a, nullptr), fresh_of(b, nullptr));
    for (const char* split : {"dev", "test"}) {
      const GapSummary s = PairedGap(fresh_of(a, split), fresh_of(b, split));
      if (s.n > 0) g.by_split[split] = s;
    }
  }
  for (const auto& v : in.variants) {
    if (v.name == "S3" || v.config != reasoning::AblationConfig::kS3) continue;
    gaps[v.name + "-S3"].all = PairedGap(fresh_of("S3", nullptr), fresh_of(v.name, nullptr));
  }
  return gaps;
}

}  // namespace

Summary Summarize(const SummaryInputs& in, const std::vector<DecisionRow>& rows, const nlohmann::json& runs,
                  const sim::ObjectLibrary& library) {
  Summary s;
  s.protocol = in.protocol;
  Rows all_rows;
  for (const auto& r : rows) all_rows.push_back(&r);
  const RunCounts counts = CountRuns(runs);
  for (const auto& variant : in.variants) s.configs[variant.name] = SummarizeConfig(in, variant, all_rows, counts, library);
  s.gaps = GapsOf(in, all_rows);
  // the baselines of the first config's decision points (their strata are that config's)
  if (!in.configs.empty() && s.configs.count(in.configs.front())) {
    s.baselines = s.configs.at(in.configs.front()).baselines;
    s.baselines_config = in.configs.front();
  }
  s.paper_reference = {{"S1", {53.79, 2.40}}, {"S2", {88.27, 3.20}}, {"S3", {91.35, 5.90}}};
  s.episodes = in.episodes;
  s.runs = runs.size();
  s.grid_runs = in.grid_runs;
  s.complete = runs.size() == in.grid_runs;
  s.decisions = rows.size();
  s.backend = in.backend;
  s.executor = in.executor;
  s.users = in.users_per_split;
  return s;
}

// ---------------------------------------------------------------------------------------------
// summary.json

nlohmann::json RunsNeededJson(const std::optional<stats::RunsNeeded>& r) {
  if (!r) return nullptr;
  return {{"detect_pct", r->detect}, {"alpha", r->alpha}, {"power", r->power}, {"users", r->clusters},
          {"trials_per_user", r->trials_per_cluster}, {"between_user_variance", r->between_cluster_variance},
          {"within_user_variance", r->within_cluster_variance}, {"trials_per_user_needed", OptionalNumber(r->trials_per_cluster_needed)},
          {"users_needed", OptionalNumber(r->clusters_needed)}};
}

nlohmann::json IntervalsJson() {
  return {{"ci95_pct", "independent: normal approximation, decisions taken as independent draws (too narrow: they cluster)"},
          {"ci95_clustered_pct", {{"method", "percentile bootstrap resampling users, then trials (episode, seed, lighting) within each drawn user; "
                                             "paired on the same decision points for a gap"},
                                  {"seed", kSummaryBootstrap.seed}, {"resamples", kSummaryBootstrap.resamples}}},
          {"p_value", "two-sided sign-flip permutation over users (each user's paired differences flipped together), exact up to 20 users"}};
}

nlohmann::json Satisfaction::ToJson() const {
  if (n == 0) return {{"n", 0}};
  return {{"n", n}, {"satisfaction_pct", pct}, {"ci95_pct", ci95_pct}, {"ci95_clustered_pct", IntervalJson(ci95_clustered_low_pct, ci95_clustered_high_pct)},
          {"share_4_5_pct", share_4_5_pct}, {"mean_likert", mean_likert}};
}

nlohmann::json Scores::ToJson() const {
  nlohmann::json j = {{"new_objects", new_objects.ToJson()}};
  for (const auto& [stratum, s] : by_stratum) j["by_stratum"][stratum] = s.ToJson();
  return j;
}

nlohmann::json BaselineSummary::ToJson() const {
  nlohmann::json j = scores.ToJson();
  if (analytic_pct) {
    j["analytic_pct"] = *analytic_pct;
    j["draws_per_decision"] = draws_per_decision;
  }
  j["normalized_score"] = OptionalNumber(normalized_score);
  return j;
}

namespace {
nlohmann::json BaselinesJson(const std::map<std::string, BaselineSummary>& baselines) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, b] : baselines) j[name] = b.ToJson();
  return j;
}
template <typename Key>
nlohmann::json SatisfactionsJson(const std::map<Key, Satisfaction>& table) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [key, s] : table) {
    if constexpr (std::is_same_v<Key, int>) j[std::to_string(key)] = s.ToJson();
    else j[key] = s.ToJson();
  }
  return j;
}
}  // namespace

nlohmann::json SplitSummary::ToJson() const {
  nlohmann::json j = scores.ToJson();
  j["baselines"] = BaselinesJson(baselines);
  j["normalized_score"] = OptionalNumber(normalized_score);
  return j;
}

nlohmann::json LatencySummary::ToJson() const {
  return {{"n", n}, {"median_ms", median_ms}, {"p95_ms", p95_ms}, {"perception_median_ms", perception_median_ms},
          {"memory_median_ms", memory_median_ms}, {"reasoning_median_ms", reasoning_median_ms}};
}

nlohmann::json DeskVersusDecision::ToJson() const {
  return {{"decision", decision.ToJson()}, {"desk", desk.ToJson()}, {"n", n}, {"gap_pct", gap_pct}, {"gap_ci95_pct", OptionalNumber(gap_ci95_pct)},
          {"gap_ci95_clustered_pct", IntervalJson(gap_ci95_clustered_low_pct, gap_ci95_clustered_high_pct)}};
}

nlohmann::json ExecutionSummary::ToJson() const {
  nlohmann::json splits = nlohmann::json::object();
  for (const auto& [split, s] : by_split) splits[split] = s.ToJson();
  nlohmann::json categories = nlohmann::json::object();
  for (const auto& [category, c] : by_category) {
    categories[category] = {{"placed", c.placed}, {"attempted", c.attempted}, {"success_pct", 100.0 * c.placed / c.attempted}};
  }
  return {{"new_objects", new_objects.ToJson()}, {"all_decisions", all_decisions.ToJson()}, {"statuses", statuses},
          {"not_placed", not_placed}, {"attempted", attempted}, {"success_pct", success_pct}, {"by_category", categories},
          {"plan_ms_median", plan_ms_median}, {"wall_s_median", wall_s_median}, {"desk_vs_decision", desk_vs_decision.ToJson()},
          {"by_split", splits}, {"confirmed", confirmed}, {"retried", retried}, {"made_room", made_room}, {"outside_region", outside_region}};
}

nlohmann::json ConfigSummary::ToJson() const {
  nlohmann::json j = scores.ToJson();
  j["all_decisions"] = all_decisions.ToJson();
  j["baselines"] = BaselinesJson(baselines);
  j["normalized_score"] = OptionalNumber(normalized_score);
  for (const auto& [split, s] : by_split) j["by_split"][split] = s.ToJson();
  j["execution"] = execution.ToJson();
  j["perception"] = {{"backend", perception_backend}, {"not_perceived", not_perceived}, {"phantom_decisions", phantom_decisions},
                     {"extra_decisions", extra_decisions}};
  const IdentityWindows& w = identity_windows;
  nlohmann::json windows = w.ToJson();
  auto rate = [](int k, int n) { return n > 0 ? nlohmann::json(internal::Round4(double(k) / n)) : nlohmann::json(nullptr); };
  j["identity"] = {{"backend", identity_backend}, {"wrong_user_decisions", wrong_user_decisions},
                   {"unknown_user_decisions", unknown_user_decisions}, {"decisions", decisions}, {"face_frames", face_frames},
                   {"stranger_writes", stranger_writes},
                   {"windows", windows}};
  j["identity"]["windows"].update({{"frr", rate(w.false_rejects, w.genuine)}, {"misidentification_rate", rate(w.misidentified, w.genuine)},
                                   {"far", rate(w.false_accepts, w.impostor)}});
  j["latency_all"] = latency_all.ToJson();
  j["latency_reasoner"] = latency_reasoner.ToJson();
  j["latency_new"] = latency_new.ToJson();
  j["fallbacks"] = fallbacks;
  j["fallback_reasons"] = fallback_reasons;
  if (!by_lighting.empty()) j["by_lighting"] = SatisfactionsJson(by_lighting);
  if (!by_session.empty()) j["by_session"] = SatisfactionsJson(by_session);
  if (!by_user.empty()) j["by_user"] = SatisfactionsJson(by_user);
  j["time"] = {{"run_wall_s", run_wall_s}, {"stages_s", stages.ToJson()}};
  return j;
}

nlohmann::json GapSummary::ToJson() const {
  if (n == 0) return {{"n", 0}};
  return {{"n", n}, {"users", users}, {"gap_pct", gap_pct}, {"ci95_pct", OptionalNumber(ci95_pct)}, {"beyond_ci", beyond_ci},
          {"ci95_clustered_pct", IntervalJson(ci95_clustered_low_pct, ci95_clustered_high_pct)},
          {"beyond_clustered_ci", beyond_clustered_ci}, {"p_value", p_value}, {"runs_needed", RunsNeededJson(runs_needed)}};
}

nlohmann::json GapRow::ToJson() const {
  nlohmann::json j = {{"all", all.ToJson()}};
  for (const auto& [split, g] : by_split) j[split] = g.ToJson();
  return j;
}

nlohmann::json Summary::ToJson() const {
  nlohmann::json j = {{"schema_version", kSummarySchemaVersion}, {"protocol", protocol}, {"configs", nlohmann::json::object()}};
  j["intervals"] = IntervalsJson();
  for (const auto& [name, c] : configs) j["configs"][name] = c.ToJson();
  for (const auto& [name, g] : gaps) j["gaps"][name] = g.ToJson();
  if (!baselines_config.empty()) {
    j["baselines"] = BaselinesJson(baselines);
    j["baselines_config"] = baselines_config;
  }
  for (const auto& [config, p] : paper_reference) {
    j["paper_reference"][config] = {{"satisfaction_pct", p.satisfaction_pct}, {"latency_s", p.latency_s}};
  }
  j["episodes"] = episodes;
  j["runs"] = runs;
  j["grid_runs"] = grid_runs;
  j["complete"] = complete;
  j["decisions"] = decisions;
  j["backend"] = backend;
  j["executor"] = executor;
  j["users"] = users;
  j["wall_s"] = wall_s;
  if (shards > 0) j["shards"] = shards;
  return j;
}

// ---------------------------------------------------------------------------------------------
// run.json's summary_inputs

nlohmann::json SummaryInputs::ToJson() const {
  nlohmann::json v = nlohmann::json::array();
  for (const auto& x : variants) v.push_back({{"name", x.name}, {"config", reasoning::AblationConfigName(x.config)}, {"identity", x.identity}});
  return {{"protocol", protocol}, {"perception", perception}, {"executor", executor}, {"backend", backend}, {"configs", configs},
          {"variants", v}, {"users_per_split", users_per_split}, {"episodes", episodes}, {"grid_runs", grid_runs}};
}

SummaryInputs SummaryInputs::FromJson(const nlohmann::json& j, const std::string& file) {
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

}  // namespace hitf::harness
