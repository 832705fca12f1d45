// The reporters: summary.md from the typed Summary, and the files of a results folder.
#include "harness/report.h"

#include <algorithm>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

#include "sim/sim.h"

namespace hitf::harness {
namespace {

std::string Fixed(double v, int digits) { return FormatFixed(v, digits); }

// "[low, high]" of a clustered interval, or "" when there is none
std::string Interval(const std::optional<double>& low, const std::optional<double>& high) {
  return low && high ? "[" + Fixed(*low, 1) + ", " + Fixed(*high, 1) + "]" : std::string();
}

// "89.0 % [83.1, 93.0] ± 3.1 (n=153)": the clustered interval, then the independent half-width
std::string Sat(const Satisfaction& s) {
  if (s.n == 0) return "-";
  const std::string clustered = Interval(s.ci95_clustered_low_pct, s.ci95_clustered_high_pct);
  return Fixed(s.pct, 1) + " % " + (clustered.empty() ? "" : clustered + " ") + "± " + Fixed(s.ci95_pct, 1) + " (n=" + std::to_string(s.n) + ")";
}

std::string SatOf(const std::map<std::string, Satisfaction>& table, const std::string& key) {
  const auto it = table.find(key);
  return it == table.end() ? "-" : Sat(it->second);
}

std::string Norm(const std::optional<double>& v) { return v ? Fixed(*v, 2) : "-"; }

// "+4.1 [-1.2, 9.8] ± 5.9, p = 0.16 (n=153, 17 users)"
std::string GapText(const GapSummary* g) {
  if (!g || g->n == 0) return "–";
  const std::string clustered = Interval(g->ci95_clustered_low_pct, g->ci95_clustered_high_pct);
  const std::string ci = g->ci95_pct ? " ± " + Fixed(*g->ci95_pct, 1) : " (no CI: one point)";
  return (g->gap_pct >= 0 ? "+" : "") + Fixed(g->gap_pct, 1) + (clustered.empty() ? "" : " " + clustered) + ci + ", p " +
         (g->p_value < 0.001 ? std::string("") : "= ") + PValueText(g->p_value) + " (n=" + std::to_string(g->n) + ", " + std::to_string(g->users) + " users)";
}

// a markdown table's header: "| a | b |\n|---|---|\n"
std::string Header(const std::vector<std::string>& columns) {
  std::string out = "|", rule = "|";
  for (const auto& c : columns) out += " " + c + " |", rule += "---|";
  return out + "\n" + rule + "\n";
}

void HeadlineTable(const Summary& summary, std::ostream& md) {
  md << "Protocol `" << summary.protocol << "`. Satisfaction rates the region each decision names (Likert 5/4/2/1 by grid distance to the "
        "user's region, as %); new objects only. Normalized = (policy - random) / (oracle - random), with random's analytic "
        "value. [low, high] is the clustered 95 % CI (users, then their trials, resampled: the one to judge by); ± is the "
        "independent one (decisions taken as independent draws: too narrow), beside it for comparison.\n\n";
  md << Header({"config", "satisfaction, new objects", "inferable", "not inferable", "normalized", "paper (GPT-4o, real desk)",
                "executed: rated where it rests", "decision latency median / p95"});
  for (const auto& [name, c] : summary.configs) {
    const auto paper = summary.paper_reference.find(name);
    md << "| " << name << " | " << Sat(c.scores.new_objects) << " | " << SatOf(c.scores.by_stratum, "inferable") << " | "
       << SatOf(c.scores.by_stratum, "not_inferable") << " | " << Norm(c.normalized_score) << " | "
       << (paper != summary.paper_reference.end() ? Fixed(paper->second.satisfaction_pct, 2) + " %" : std::string("-")) << " | "
       << Sat(c.execution.new_objects) << " | " << Fixed(c.latency_all.median_ms, 2) << " / " << Fixed(c.latency_all.p95_ms, 2) << " ms |\n";
  }
  if (summary.baselines_config.empty()) return;
  for (const auto& [b, s] : summary.baselines) {
    md << "| baseline `" << b << "` | " << Sat(s.scores.new_objects) << " | " << SatOf(s.scores.by_stratum, "inferable") << " | "
       << SatOf(s.scores.by_stratum, "not_inferable") << " | " << Norm(s.normalized_score) << " | "
       << (b == "random" && s.analytic_pct ? "analytic " + Fixed(*s.analytic_pct, 1) + " %" : std::string("-")) << " | - | - |\n";
  }
  md << "\nBaselines are asked at the same decision points as " << summary.baselines_config
     << " (the strata are that config's); `random` is the mean over its " << kRandomDraws << " draws at each point.\n";
}

// dev and test users apart
void SplitTable(const Summary& summary, std::ostream& md) {
  if (std::none_of(summary.configs.begin(), summary.configs.end(), [](const auto& c) { return !c.second.by_split.empty(); })) return;
  md << "\n" << Header({"config", "split", "satisfaction, new objects", "inferable", "not inferable", "oracle", "random", "majority", "normalized"});
  for (const auto& [name, c] : summary.configs) {
    for (const auto& [split, sc] : c.by_split) {
      const SplitSummary& scores = sc;  // (a structured binding cannot be captured in C++20 by clang 14)
      auto baseline = [&](const char* b) { return scores.baselines.count(b) ? Sat(scores.baselines.at(b).scores.new_objects) : std::string("-"); };
      md << "| " << name << " | " << split << " | " << Sat(sc.scores.new_objects) << " | " << SatOf(sc.scores.by_stratum, "inferable")
         << " | " << SatOf(sc.scores.by_stratum, "not_inferable") << " | " << baseline("oracle") << " | " << baseline("random") << " | "
         << baseline("majority") << " | " << Norm(sc.normalized_score) << " |\n";
    }
  }
}

void GapTable(const Summary& summary, std::ostream& md) {
  if (summary.gaps.empty()) return;
  md << "\nGaps between configs on the same new-object decision points (paired; points of satisfaction; [clustered 95 % CI] ± "
        "independent; p: sign-flip permutation over users). The last column: the trials per user a "
     << Fixed(kSizedGapPct, 0) << "-point gap over all users would need to be found (80 % power, two-sided 0.05), from these users' variance:\n\n"
     << Header({"gap", "all users", "dev", "test", "trials per user for " + Fixed(kSizedGapPct, 0) + " points"});
  for (const auto& [name, g] : summary.gaps) {
    const GapRow& row = g;  // (a structured binding cannot be captured in C++20 by clang 14)
    auto split = [&](const char* s) { return row.by_split.count(s) ? &row.by_split.at(s) : nullptr; };
    md << "| " << name << " | " << GapText(&g.all) << " | " << GapText(split("dev")) << " | " << GapText(split("test")) << " | "
       << RunsNeededText(g.all.runs_needed) << " |\n";
  }
}

// the sessions protocol: new-object satisfaction per session
void LearningCurve(const Summary& summary, std::ostream& md) {
  int sessions = 0;
  for (const auto& [name, c] : summary.configs) {
    if (!c.by_session.empty()) sessions = std::max(sessions, c.by_session.rbegin()->first);
  }
  if (sessions == 0) return;
  md << "\nLearning curve: satisfaction on new objects per session.\n\n| config |";
  for (int k = 1; k <= sessions; ++k) md << " " << k << " |";
  md << "\n|---|";
  for (int k = 1; k <= sessions; ++k) md << "---|";
  md << "\n";
  for (const auto& [name, c] : summary.configs) {
    md << "| " << name << " |";
    for (int k = 1; k <= sessions; ++k) {
      const auto s = c.by_session.find(k);
      md << " " << (s != c.by_session.end() && s->second.n ? Fixed(s->second.pct, 1) : std::string("-")) << " |";
    }
    md << "\n";
  }
}

std::string DeskGap(const DeskVersusDecision& d) {
  if (d.n == 0) return "-";
  const std::string clustered = Interval(d.gap_ci95_clustered_low_pct, d.gap_ci95_clustered_high_pct);
  return (d.gap_pct >= 0 ? "+" : "") + Fixed(d.gap_pct, 1) + (clustered.empty() ? "" : " " + clustered) +
         (d.gap_ci95_pct ? " ± " + Fixed(*d.gap_ci95_pct, 1) : std::string()) + " pt";
}

// the desk as the user finds it beside the decision (new objects), overall and per user split,
// with how the targets were reached
void DeskTable(const Summary& summary, std::ostream& md) {
  md << "\nThe desk as the user finds it beside the decision (new objects): the paired gap is desk - decision per decision, in "
        "points of satisfaction. Outside region: the decided region was full and no room could be made. Made room: objects slid "
        "aside first. Retried: the desk look after a placement did not find the object at its target. Confirmed: the last look did.\n\n"
     << Header({"config", "split", "decision", "desk", "gap", "no target", "outside region", "made room", "retried", "confirmed"});
  for (const auto& [name, c] : summary.configs) {
    const ExecutionSummary& e = c.execution;
    const auto no_target = e.statuses.find("no_target");
    md << "| " << name << " | all | " << Sat(e.desk_vs_decision.decision) << " | " << Sat(e.desk_vs_decision.desk) << " | "
       << DeskGap(e.desk_vs_decision) << " | " << (no_target != e.statuses.end() ? no_target->second : 0) << " | " << e.outside_region
       << " | " << e.made_room << " | " << e.retried << " | " << e.confirmed << " |\n";
    for (const auto& [split, d] : e.by_split) {
      md << "| " << name << " | " << split << " | " << Sat(d.decision) << " | " << Sat(d.desk) << " | " << DeskGap(d) << " | | | | | |\n";
    }
  }
}

// what the executor achieved, apart from what was decided, overall and per category
void ExecutionTables(const Summary& summary, std::ostream& md) {
  md << "\nExecution (executor `" << summary.executor << "`): placements attempted and placed; the decision scores above do not depend on it.\n\n"
     << Header({"config", "attempted", "placed", "plan ms (median)", "execution s (median, wall)", "other outcomes"});
  std::set<std::string> categories;
  for (const auto& [name, c] : summary.configs) {
    const ExecutionSummary& e = c.execution;
    std::string others;
    for (const auto& [status, n] : e.statuses) {
      if (status != "placed") others += (others.empty() ? "" : ", ") + status + " " + std::to_string(n);
    }
    md << "| " << name << " | " << e.attempted << " | " << Fixed(e.success_pct, 1) << " % | " << Fixed(e.plan_ms_median, 1) << " | "
       << Fixed(e.wall_s_median, 2) << " | " << others << " |\n";
    for (const auto& [category, _] : e.by_category) categories.insert(category);
  }
  DeskTable(summary, md);
  if (categories.empty()) return;
  std::vector<std::string> columns = {"category"};
  for (const auto& [name, _] : summary.configs) columns.push_back(name);
  md << "\n" << Header(columns);
  for (const auto& category : categories) {
    md << "| " << category << " |";
    for (const auto& [name, c] : summary.configs) {
      const auto k = c.execution.by_category.find(category);
      md << " " << (k != c.execution.by_category.end() ? std::to_string(k->second.placed) + "/" + std::to_string(k->second.attempted) : "-")
         << " |";
    }
    md << "\n";
  }
}

void TidyAndLightingTables(const Summary& summary, std::ostream& md) {
  if (summary.protocol == "tidy") {
    md << "\n" << Header({"config", "satisfaction, all tidy decisions", "executed, all tidy decisions", "not placed"});
    for (const auto& [name, c] : summary.configs) {
      md << "| " << name << " | " << Sat(c.all_decisions) << " | " << Sat(c.execution.all_decisions) << " | " << c.execution.not_placed << " |\n";
    }
  }
  std::set<std::string> lightings;
  for (const auto& [name, c] : summary.configs) {
    for (const auto& [light, _] : c.by_lighting) lightings.insert(light);
  }
  if (lightings.size() <= 1) return;
  std::vector<std::string> columns = {"config"};
  for (const auto& l : lightings) columns.push_back(l + " (all decisions)");
  md << "\n" << Header(columns);
  for (const auto& [name, c] : summary.configs) {
    md << "| " << name << " |";
    for (const auto& l : lightings) md << " " << SatOf(c.by_lighting, l) << " |";
    md << "\n";
  }
}

// what perception and identity cost, and where the policy under test failed over
void CostLines(const Summary& summary, std::ostream& md) {
  std::string perception, identity, fallback;
  for (const auto& [config, c] : summary.configs) {
    perception += " " + config + " (" + c.perception_backend + "): " + std::to_string(c.not_perceived) + " objects not perceived (rated 1), " +
                  std::to_string(c.phantom_decisions) + " phantom and " + std::to_string(c.extra_decisions) + " extra decisions (not rated);";
    identity += " " + config + " (" + c.identity_backend + "): " + std::to_string(c.wrong_user_decisions) + " of " + std::to_string(c.decisions) +
                " decisions for the wrong user's history, " + std::to_string(c.unknown_user_decisions) + " for nobody confirmed, " +
                std::to_string(c.face_frames) + " face frames";
    const IdentityWindows& w = c.identity_windows;
    if (w.genuine + w.impostor > 0) {
      identity += "; by window: " + std::to_string(w.false_rejects) + " of " + std::to_string(w.genuine) + " genuine not confirmed (" +
                  std::to_string(w.misidentified) + " taken for someone else), " + std::to_string(w.false_accepts) + " of " +
                  std::to_string(w.impostor) + " stranger and refuser windows confirmed as someone; " + std::to_string(c.stranger_writes) +
                  " β rows written while a stranger or a refuser sat";
    }
    identity += ";";
    if (c.fallbacks == 0) continue;
    std::string kinds;
    for (const auto& [kind, n] : c.fallback_reasons) kinds += (kinds.empty() ? "" : ", ") + kind + " " + std::to_string(n);
    fallback += " " + config + " " + std::to_string(c.fallbacks) + " of " + std::to_string(c.decisions) + " (" + kinds + ");";
  }
  if (!perception.empty()) md << "\nPerception:" << perception << "\n";
  if (!identity.empty()) md << "\nIdentity:" << identity << "\n";
  if (!fallback.empty()) md << "\nFallbacks (the policy failed and the embedded reasoner decided; rated as made):" << fallback << "\n";
}

// where the runs' wall-clock time went, per config: seconds by stage (kRunStages) summed over the
// runs, and their share of the runs' time
void TimeTable(const Summary& summary, std::ostream& md) {
  bool any = false;
  for (const auto& [name, c] : summary.configs) any |= c.run_wall_s > 0;
  if (!any) return;
  std::vector<std::string> columns = {"config", "runs' wall s"};
  for (const RunStage& stage : kRunStages) columns.push_back(stage.name);
  columns.push_back("other");
  md << "\nWhere the time goes (wall-clock seconds summed over the runs, and their share; workers side by side each count; "
        "`arm` holds its own planning and physics):\n\n"
     << Header(columns);
  for (const auto& [name, c] : summary.configs) {
    if (c.run_wall_s <= 0) continue;
    const double wall = c.run_wall_s;  // (clang 14 captures no structured binding)
    auto cell = [wall](double s) { return Fixed(s, 1) + " (" + Fixed(100 * s / wall, 0) + " %)"; };
    double timed = 0;
    md << "| " << name << " | " << Fixed(c.run_wall_s, 1) << " |";
    for (const RunStage& stage : kRunStages) {
      const auto it = c.stages.seconds().find(stage.name);
      const double s = it == c.stages.seconds().end() ? 0 : it->second;
      timed += s;
      md << " " << cell(s) << " |";
    }
    md << " " << cell(std::max(0.0, c.run_wall_s - timed)) << " |\n";
  }
}

void Footer(const Summary& summary, std::ostream& md) {
  md << "\n" << summary.runs << " episode runs, " << summary.decisions << " decisions (baselines included), "
     << "reasoner backend " << summary.backend << ", " << Fixed(summary.wall_s, 1) << " s wall clock"
     << (summary.shards > 1 ? " (the longest of " + std::to_string(summary.shards) + " shards)" : std::string()) << ".\n";
  if (!summary.complete) {
    md << "\nA part of the grid: " << summary.runs << " of its " << summary.grid_runs
       << " runs (`hitf merge` combines the shards' folders into the whole).\n";
  }
}

std::string Csv(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace

std::string FormatFixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

std::string PValueText(double p) { return p < 0.001 ? "< 0.001" : FormatFixed(p, 3); }

std::string RunsNeededText(const std::optional<stats::RunsNeeded>& r) {
  if (!r) return "- (one user)";
  if (r->trials_per_cluster_needed) return Fixed(*r->trials_per_cluster_needed, 0) + " (now " + Fixed(r->trials_per_cluster, 1) + ")";
  return "none suffices: " + Fixed(r->clusters_needed.value_or(0), 0) + " users (now " + std::to_string(r->clusters) + ")";
}

std::string SummaryMarkdown(const Summary& summary) {
  std::ostringstream md;
  HeadlineTable(summary, md);
  SplitTable(summary, md);
  GapTable(summary, md);
  LearningCurve(summary, md);
  ExecutionTables(summary, md);
  TidyAndLightingTables(summary, md);
  CostLines(summary, md);
  TimeTable(summary, md);
  Footer(summary, md);
  return md.str();
}

void WriteDecisionFiles(const std::filesystem::path& out, const std::vector<DecisionRow>& rows) {
  std::ofstream jsonl(out / "decisions.jsonl"), csv(out / "decisions.csv");
  csv << "episode,seed,step,config,policy,user,user_split,believed_user,object,is_new,stratum,source,backend,fallback,next_to,"
         "decided_region,target_region,target_x_m,target_y_m,status,rest_region,rest_x_m,rest_y_m,preferred_region,likert,distance,"
         "execution_likert,execution_distance,made_room,retried,confirmed,lighting,latency_ms,perception_ms,memory_ms,reasoning_ms,failure,"
         "target_note\n";
  for (const auto& r : rows) {
    jsonl << JsonText(r.ToJson()) << "\n";
    csv << Csv(r.episode) << "," << r.seed << "," << r.step << "," << r.config << "," << r.policy << "," << Csv(r.user) << ","
        << r.user_split << "," << Csv(r.believed_user) << "," << Csv(r.object) << "," << (r.is_new ? 1 : 0) << "," << r.stratum << ","
        << r.source << "," << r.backend << "," << (r.fallback ? 1 : 0) << "," << Csv(r.next_to) << "," << r.decided_region << ","
        << r.target_region << "," << r.target_x_m << "," << r.target_y_m << "," << DecisionOutcomeName(r.status) << "," << r.rest_region << "," << r.rest_x_m
        << "," << r.rest_y_m << "," << r.preferred_region << "," << r.likert << "," << r.distance << "," << r.execution_likert << ","
        << r.execution_distance << "," << r.made_room << "," << (r.retried ? 1 : 0) << "," << (r.confirmed ? 1 : 0) << "," << r.lighting
        << "," << r.latency_ms << "," << r.perception_ms << "," << r.memory_ms << "," << r.reasoning_ms << "," << Csv(r.failure) << ","
        << Csv(r.target_note) << "\n";
  }
  if (!jsonl || !csv) throw std::runtime_error("cannot write the decisions files in " + out.string());
}

void WriteResultsFolder(StagedFolder& staged, const nlohmann::json& run, const std::vector<DecisionRow>& rows, const Summary& summary) {
  const std::filesystem::path& out = staged.path();
  sim::WriteTextFile(out / "run.json", JsonText(run, 2) + "\n");
  WriteDecisionFiles(out, rows);
  sim::WriteTextFile(out / "summary.json", JsonText(summary.ToJson(), 2) + "\n");
  sim::WriteTextFile(out / "summary.md", SummaryMarkdown(summary));
  staged.Commit();
}

}  // namespace hitf::harness
