// hitf ablation: S1/S2/S3 over the scripted episodes; the paper's Table 3 and a results folder.
#include <algorithm>
#include <chrono>
#include <iostream>

#include "app/internal/ablation_jobs.h"
#include "app/internal/args.h"
#include "app/internal/reasoner_args.h"
#include "app/internal/commands.h"
#include "app/internal/param_args.h"
#include "app/internal/plots.h"
#include "harness/protocols.h"
#include "harness/experiment.h"
#include "harness/experiment_spec.h"
#include "harness/report.h"

namespace hitf::app {
namespace {

// the run-control options of hitf ablation (how and where it runs; the experiment is the spec's)
std::vector<OptionSpec> RunControlOptions() {
  return {
      {"spec", "FILE", "a recorded experiment: a run.json (its \"config\") or a spec object; the options given beside it override it", ""},
      {"print-spec", "", "print the experiment's spec as JSON (the defaults, --spec's and the options given) and exit", ""},
      {"no-plots", "", "do not draw the results' PNGs (OUT/plots/, by tools/plot/ablation with matplotlib)", ""},
      {"jobs", "N", "worker processes, each running a share of the episode runs (results identical to --jobs 1; default: the number of cores)", ""},
      {"shard", "K/N|env|env/N", "run only the K-th of N disjoint slices of the config x seed x lighting x episode grid (env: from "
                                 "SLURM_ARRAY_TASK_ID / JOB_COMPLETION_INDEX); hitf merge combines the slices' folders", ""},
      {"progress-file", "FILE", "write the progress to FILE after each run (what --jobs reads from its workers)", ""},
  };
}

// the defaults the command line starts from (a results folder in out/ablation)
harness::AblationOptions CommandLineDefaults() {
  harness::AblationOptions o;
  o.out = "out/ablation";
  return o;
}

// the experiment: the --spec file's (or the defaults), then every option given
harness::AblationOptions ExperimentFromArgs(const Args& args) {
  const harness::AblationOptions defaults = CommandLineDefaults();
  const JsonLimits limits = JsonLimitsFromArgs(args);
  harness::AblationOptions o = defaults;
  if (auto spec = args.Get("spec")) {
    o = harness::ExperimentSpecFromJson(ReadJsonFile(*spec, limits), *spec);
    o.out = defaults.out;  // the results go where this command says, never over the recorded folder unasked
  }
  ApplyArgs(harness::ExperimentParams(), args, o);
  o.reasoner = ReasonerOptionsFromArgs(args, o.reasoner);
  o.json_limits = limits;
  CheckOptions(o);
  return o;
}

}  // namespace

int AblationCommand(int argc, char** argv, int first) {
  DieWithParentIfWorker();
  std::vector<OptionSpec> specs = OptionSpecsOf(harness::ExperimentParams(), CommandLineDefaults());
  for (auto& s : ReasonerOptionSpecs()) specs.push_back(std::move(s));
  for (auto& s : RunControlOptions()) specs.push_back(std::move(s));
  specs.push_back(MaxInputOption());
  return RunCommand(specs, argc, argv, first, 0, {"hitf ablation [--protocol paper|tidy|sessions|office] [--configs S1,S2,S3] [--users DIR|FILE] [--seeds N] [--spec FILE] [OPTIONS]",
      "Runs the benchmark under each ablation config: by default the paper's protocol (each user's\n"
      "own arranged desk, new objects one at a time, only O_new decided); or the scripted multi-user\n"
      "episodes (--protocol tidy); or ten sessions per user with corrections (--protocol sessions).\n"
      "Rates every decision with the seated user's hidden rules, beside the oracle, random and\n"
      "majority baselines asked at the same points; prints the tables and writes run.json,\n"
      "decisions.csv, decisions.jsonl, summary.json and summary.md into --out. --spec OUT/run.json\n"
      "reruns a recorded experiment."},
      [&](const Args& args) -> int {
    harness::AblationOptions o = ExperimentFromArgs(args);
  if (args.Flag("print-spec")) {
    std::cout << JsonText(harness::ExperimentSpecJson(o), 2) << "\n";
    return 0;
  }
    // a shard's folder (or a worker's) is plotted once merged
    const bool plots = !args.Flag("no-plots") && !args.Get("shard") && !args.Get("progress-file");
    if (auto v = args.Get("shard")) o.shard = harness::ParseShard(*v);
    const long long cores = std::max(1L, sysconf(_SC_NPROCESSORS_ONLN));
    const int jobs = args.Get("jobs") ? int(args.Integer("jobs", 1, 1024)) : int(std::min(cores, 1024LL));
    // progress on a terminal only: the runs, decisions, elapsed and remaining time on one line
    const bool tty = isatty(STDERR_FILENO);
    if (jobs > 1) {
      std::vector<std::string> pass;  // this command's arguments, less those each worker gets its own of
      for (int i = first; i < argc; ++i) {
        const std::string a = argv[i];
        bool dropped = false;
        for (const char* own : {"--out", "--jobs", "--shard", "--progress-file"}) {
          if (a == own) dropped = true, ++i;  // and its value
          else if (a.rfind(std::string(own) + "=", 0) == 0) dropped = true;
        }
        if (!dropped) pass.push_back(a);
      }
      const int rc = RunAblationWorkers(pass, o, jobs, tty);
      if (rc == 0 && plots) DrawPlots("ablation", o.out, std::filesystem::path(o.out) / "plots");
      return rc;
    }
    const auto progress_file = args.Get("progress-file");
    const auto start = std::chrono::steady_clock::now();
    harness::Summary summary;
    harness::ExperimentHooks hooks;
    hooks.after_run = [&](const harness::GridRunInfo&, const harness::EpisodeResult&, const harness::AblationProgress& p) {
      if (progress_file) WriteProgressFile(*progress_file, p);
      if (tty) {
        std::cerr << "\r" << ProgressLine(p, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()) << "\x1b[K"
                  << std::flush;
      }
    };
    try {
      summary = harness::RunAblation(o, hooks);
    } catch (const std::exception&) {
      if (tty) std::cerr << "\n";
      RethrowKeepingOutput(o.out.string());
    }
    if (tty) std::cerr << "\n";
    std::cout << harness::SummaryMarkdown(summary) << "results: " << o.out.string() << "\n";
    if (plots) DrawPlots("ablation", o.out, std::filesystem::path(o.out) / "plots");
    return 0;
  });
}

int MergeCommand(int argc, char** argv, int first) {
  std::vector<OptionSpec> specs = {
      {"out", "DIR", "the merged results folder", ""},
      {"no-plots", "", "do not draw the merged results' PNGs (OUT/plots/)", ""},
  };
  specs.push_back(MaxInputOption());
  return RunCommand(specs, argc, argv, first, 100000, {"hitf merge DIR... --out DIR",
      "Combines the results folders of shards of one ablation grid (hitf ablation --shard K/N, one\n"
      "per Slurm array task or Kubernetes index) into one folder whose tables are the unsharded\n"
      "run's: the runs and decisions in grid order, the stores and policy logs copied, summary.json\n"
      "and summary.md computed again. Refuses folders of other grids, options or code, and a run\n"
      "held twice; folders that leave runs out give the tables of the runs they hold."},
      [&](const Args& args) -> int {
    if (args.positional().empty()) throw UsageError("hitf merge needs the shards' folders (hitf merge DIR... --out DIR)");
    std::vector<std::filesystem::path> folders(args.positional().begin(), args.positional().end());
    harness::MergeOptions merge;
    merge.limits = JsonLimitsFromArgs(args);
    const std::string out = args.Require("out");
    harness::Summary summary;
    try {
      summary = harness::MergeAblation(folders, out, merge);
    } catch (const std::exception&) {
      RethrowKeepingOutput(out);
    }
    std::cout << harness::SummaryMarkdown(summary) << "results: " << out << "\n";
    if (!args.Flag("no-plots")) DrawPlots("ablation", out, std::filesystem::path(out) / "plots");
    return 0;
  });
}

}  // namespace hitf::app
