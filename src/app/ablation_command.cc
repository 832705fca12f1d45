// hitf ablation: S1/S2/S3 over the scripted episodes; the paper's Table 3 and a results folder.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>

#include "app/internal/ablation_jobs.h"
#include "app/internal/args.h"
#include "app/internal/reasoner_args.h"
#include "app/internal/commands.h"
#include "app/internal/identity_args.h"
#include "app/internal/perception_args.h"
#include "harness/harness.h"

extern "C" char** environ;

namespace hitf::app {
namespace {

// the results folder's figures: tools/plot/plot_ablation (matplotlib) into OUT/plots/. A run is
// never lost to its plots: a failure is reported on stderr with the tool's own message.
void DrawPlots(const std::filesystem::path& out) {
  const char* env = std::getenv("HITF_PLOT_PYTHON");
  const std::string python = env && *env ? env : HITF_PLOT_PYTHON;
  const std::string tool = (DataRoot() / "tools" / "plot" / "plot_ablation").string();
  const std::filesystem::path log = out / "plots" / "plot.log";
  std::filesystem::create_directories(log.parent_path());
  pid_t pid = -1;
  const int rc = SpawnWithFiles({python, tool, out.string(), "--out", (out / "plots").string()}, environ, log, log, &pid);
  int status = -1;
  if (rc == 0) waitpid(pid, &status, 0);
  if (rc == 0 && WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    std::cout << "plots: " << (out / "plots").string() << "\n";
    return;
  }
  std::ifstream in(log);
  std::stringstream said;
  said << in.rdbuf();
  std::cerr << "hitf: no plots (" << python << " " << tool << ": "
            << (rc != 0 ? std::string("cannot start it: ") + std::strerror(rc) : said.str().empty() ? "failed" : said.str()) << ")\n";
}

}  // namespace

int AblationCommand(int argc, char** argv, int first) {
  std::vector<OptionSpec> specs = {
      {"protocol", "NAME", "paper (the paper's Table 3: the user's own desk, new objects one at a time), tidy (the scripted "
                           "multi-user episodes of --episodes) or sessions (ten sessions per user with corrections: a learning curve)", "paper"},
      {"sessions", "N", "sessions protocol: sessions per user", "10"},
      {"configs", "LIST", "ablation configs to run", "S1,S2,S3"},
      {"commit-policy", "NAME", "which settled scenes S3's store keeps: tidy_ups (the desk as the user sets it up, after each tidy and as they leave it) "
                                "or every_change (the paper's rule)", "tidy_ups"},
      {"trials", "N", "paper protocol: trials per user", "3"},
      {"users", "DIR|FILE", "simulated user profiles, a folder with dev/ and test/ (default: the shipped scenes/users)", ""},
      {"episodes", "DIR|FILE", "tidy protocol: episode scripts (default: the shipped scenes/episodes)", ""},
      {"seeds", "N", "seeds per episode (0..N-1)", "1"},
      {"lighting", "LIST", "run every episode under each starting preset (default: each script's own)", ""},
      {"no-identity-reference", "", "skip the second S3 run with the oracle identity (S3_oracle_identity) beside S3's own", ""},
      {"handover-share", "X", "paper protocol: the share of trials whose user takes the seat from another user unannounced", "0.5"},
      {"executor", "NAME", "executor backend (arm | kinematic)", "arm"},
      {"out", "DIR", "results folder", "out/ablation"},
      {"quick", "", "a smoke run for tests: 1 seed; paper: 1 trial per user; sessions: 2 sessions; tidy: the first 3 episodes", ""},
      {"pictures", "", "write overview PNGs before and after each tidy into OUT/pictures/", ""},
      {"no-plots", "", "do not draw the results' PNGs (OUT/plots/, by tools/plot/plot_ablation with matplotlib)", ""},
      {"video", "", "write an MP4 per episode run of the overview camera, with the user, step, decision and rating over it, into OUT/videos/CONFIG/", ""},
      {"jobs", "N", "worker processes, each running a share of the episode runs (results identical to --jobs 1; default: the number of cores)", ""},
      {"shard", "K/N|env|env/N", "run only the K-th of N disjoint slices of the config x seed x lighting x episode grid (env: from "
                                 "SLURM_ARRAY_TASK_ID / JOB_COMPLETION_INDEX); hitf merge combines the slices' folders", ""},
      {"progress-file", "FILE", "write the progress to FILE after each run (what --jobs reads from its workers)", ""},
  };
  for (auto& s : ReasonerOptionSpecs()) specs.push_back(std::move(s));
  for (auto& s : PerceptionOptionSpecs()) specs.push_back(std::move(s));
  for (auto& s : IdentityOptionSpecs()) specs.push_back(std::move(s));
  specs.push_back(MaxInputOption());
  Args args(specs, argc, argv, first);
  if (args.help()) {
    std::cout << HelpText("hitf ablation [--protocol paper|tidy|sessions] [--configs S1,S2,S3] [--users DIR|FILE] [--seeds N] [OPTIONS]",
                          "Runs the benchmark under each ablation config: by default the paper's protocol (each user's\n"
                          "own arranged desk, new objects one at a time, only O_new decided); or the scripted multi-user\n"
                          "episodes (--protocol tidy); or ten sessions per user with corrections (--protocol sessions).\n"
                          "Rates every decision with the seated user's hidden rules, beside the oracle, random and\n"
                          "majority baselines asked at the same points; prints the tables and writes run.json,\n"
                          "decisions.csv, decisions.jsonl, summary.json and summary.md into --out.",
                          specs);
    return 0;
  }
  harness::AblationOptions o;
  o.protocol = harness::ParseProtocol(args.Require("protocol"));
  o.commit_policy = pipeline::ParseCommitPolicy(args.Require("commit-policy"));
  o.sessions.sessions = int(args.Integer("sessions", 1, 100));
  o.paper.trials_per_user = int(args.Integer("trials", 1, 100));
  if (o.protocol != harness::Protocol::kTidy && args.Get("episodes")) {
    throw UsageError("--episodes is for --protocol tidy (the paper protocol builds its trials from the users)");
  }
  o.configs.clear();
  for (const auto& c : args.List("configs")) o.configs.push_back(reasoning::ParseAblationConfig(c));
  if (auto v = args.Get("users")) o.users = *v;
  if (auto v = args.Get("episodes")) o.episodes = *v;
  o.seeds = int(args.Integer("seeds", 1, 1000));
  if (args.Get("lighting")) o.lighting = args.List("lighting");
  o.reasoner = ReasonerOptionsFromArgs(args);
  o.json_limits = JsonLimitsFromArgs(args);
  const PerceptionArgs perception = PerceptionArgsFrom(args);
  o.perception = perception.backend;
  o.perception_models = perception.models_dir;
  o.onnx_files = perception.onnx;
  o.depth_noise = perception.depth_noise;
  const IdentityArgs identity = IdentityArgsFrom(args);
  o.identity = identity.backend;
  o.identity_setup = identity.setup;
  o.identity_reference = !args.Flag("no-identity-reference");
  o.paper.handover_share = args.Number("handover-share", 0, 1);
  o.executor = args.Require("executor");
  o.out = args.Require("out");
  o.quick = args.Flag("quick");
  o.pictures = args.Flag("pictures");
  o.video = args.Flag("video");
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
    if (rc == 0 && plots) DrawPlots(o.out);
    return rc;
  }
  const auto progress_file = args.Get("progress-file");
  const auto start = std::chrono::steady_clock::now();
  nlohmann::json summary;
  try {
    summary = harness::RunAblation(o, [&](const harness::AblationProgress& p) {
      if (progress_file) WriteProgressFile(*progress_file, p);
      if (tty) {
        std::cerr << "\r" << ProgressLine(p, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()) << "\x1b[K"
                  << std::flush;
      }
    });
  } catch (const std::exception&) {
    if (tty) std::cerr << "\n";
    RethrowKeepingOutput(o.out.string());
  }
  if (tty) std::cerr << "\n";
  std::cout << harness::SummaryMarkdown(summary) << "results: " << o.out.string() << "\n";
  if (plots) DrawPlots(o.out);
  return 0;
}

int MergeCommand(int argc, char** argv, int first) {
  std::vector<OptionSpec> specs = {
      {"out", "DIR", "the merged results folder", ""},
      {"no-plots", "", "do not draw the merged results' PNGs (OUT/plots/)", ""},
  };
  specs.push_back(MaxInputOption());
  Args args(specs, argc, argv, first, 100000);
  if (args.help()) {
    std::cout << HelpText("hitf merge DIR... --out DIR",
                          "Combines the results folders of shards of one ablation grid (hitf ablation --shard K/N, one\n"
                          "per Slurm array task or Kubernetes index) into one folder whose tables are the unsharded\n"
                          "run's: the runs and decisions in grid order, the stores and policy logs copied, summary.json\n"
                          "and summary.md computed again. Refuses folders of other grids, options or code, and a run\n"
                          "held twice; folders that leave runs out give the tables of the runs they hold.",
                          specs);
    return 0;
  }
  if (args.positional().empty()) throw UsageError("hitf merge needs the shards' folders (hitf merge DIR... --out DIR)");
  std::vector<std::filesystem::path> folders(args.positional().begin(), args.positional().end());
  harness::MergeOptions merge;
  merge.limits = JsonLimitsFromArgs(args);
  const std::string out = args.Require("out");
  nlohmann::json summary;
  try {
    summary = harness::MergeAblation(folders, out, merge);
  } catch (const std::exception&) {
    RethrowKeepingOutput(out);
  }
  std::cout << harness::SummaryMarkdown(summary) << "results: " << out << "\n";
  if (!args.Flag("no-plots")) DrawPlots(out);
  return 0;
}

}  // namespace hitf::app
