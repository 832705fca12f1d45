// hitf ablation --jobs N: N worker processes of this same binary, each running a shard of the
// grid (its own world, renderer, GL context, WordNet and policy processes), merged at the end with
// harness::MergeAblation. A worker is `hitf ablation ... --shard k/N --out TMP/worker-k`.
#include <fcntl.h>
#include <sys/prctl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <thread>

#include "app/internal/ablation_jobs.h"
#include "common/output_folder.h"
#include "harness/report.h"

extern char** environ;

namespace hitf::app {
namespace {

using Clock = std::chrono::steady_clock;

std::string Minutes(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%d:%02d", int(s) / 60, int(s) % 60);
  return text;
}

}  // namespace

std::string ProgressLine(const harness::AblationProgress& p, double elapsed_s) {
  std::string line = "[" + std::to_string(p.runs_done) + "/" + std::to_string(p.runs_total) + " runs] " + std::to_string(p.decisions) +
                     " decisions, " + Minutes(elapsed_s) + " elapsed";
  if (p.runs_done > 0 && p.runs_done < p.runs_total) line += ", ~" + Minutes(elapsed_s / p.runs_done * (p.runs_total - p.runs_done)) + " left";
  if (!p.last.empty()) line += "  " + p.last;
  return line;
}

void WriteProgressFile(const std::filesystem::path& file, const harness::AblationProgress& p) {
  const auto tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << p.runs_done << " " << p.runs_total << " " << p.decisions << "\n";
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);  // a reader sees the old line or the new one, never half of one
}

int SpawnWithFiles(std::vector<std::string> argv, char* const* env, const std::filesystem::path& stdout_file,
                   const std::filesystem::path& stderr_file, pid_t* pid) {
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, stdout_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (stderr_file == stdout_file) posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  else posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, stderr_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const int rc = posix_spawnp(pid, args[0], &actions, nullptr, args.data(), env);
  posix_spawn_file_actions_destroy(&actions);
  return rc;
}

namespace {

namespace fs = std::filesystem;

struct Worker {
  pid_t pid = -1;
  fs::path folder, progress, log;
  int status = -1;
};

// the workers' environment: this one's, and unless it says otherwise, Mesa's llvmpipe without
// rasterizer threads of its own where the workers already fill the cores (its threads then only
// contend with the other workers: 13 % less CPU and 13 % less wall time for --jobs 2 on 2 cores)
std::vector<std::string> WorkerEnvironment(int jobs) {
  std::vector<std::string> env;
  for (char** e = environ; *e; ++e) env.emplace_back(*e);
  const long cores = std::max(1L, sysconf(_SC_NPROCESSORS_ONLN));
  if (!std::getenv("LP_NUM_THREADS")) env.push_back("LP_NUM_THREADS=" + std::to_string(std::max(0L, cores / jobs - 1)));
  env.push_back(std::string(kWorkerParentVariable) + "=" + std::to_string(getpid()));
  return env;
}

void StopWorkers(std::vector<Worker>& workers) {
  for (auto& w : workers) {
    if (w.pid > 0) kill(w.pid, SIGTERM), waitpid(w.pid, nullptr, 0);
  }
}

// starts the workers: worker k of the parent's shard K/M makes grid runs i with
// i % (M * jobs) == (K - 1) + M * k, into its own folder under `scratch`
std::vector<Worker> StartWorkers(const std::vector<std::string>& args, const harness::ShardSpec& parent, int jobs, const fs::path& scratch) {
  std::string self(4096, '\0');
  const ssize_t n = readlink("/proc/self/exe", self.data(), self.size() - 1);
  if (n <= 0) throw std::runtime_error("cannot find this program's own path (/proc/self/exe) to start workers");
  self.resize(size_t(n));
  std::vector<std::string> env_strings = WorkerEnvironment(jobs);
  std::vector<char*> env;
  for (auto& e : env_strings) env.push_back(e.data());
  env.push_back(nullptr);
  std::vector<Worker> workers{size_t(jobs)};
  for (int k = 0; k < jobs; ++k) {
    Worker& w = workers[size_t(k)];
    const std::string name = "worker-" + std::to_string(k + 1);
    w.folder = scratch / name;
    w.progress = scratch / (name + ".progress");
    w.log = scratch / (name + ".log");
    const harness::ShardSpec shard{(parent.index - 1) + parent.count * k + 1, parent.count * jobs};
    std::vector<std::string> argv_strings = {self, "ablation"};
    argv_strings.insert(argv_strings.end(), args.begin(), args.end());
    for (const std::string& extra : {std::string("--out"), w.folder.string(), std::string("--jobs"), std::string("1"), std::string("--shard"),
                                     shard.Text(), std::string("--progress-file"), w.progress.string()}) {
      argv_strings.push_back(extra);
    }
    const int rc = SpawnWithFiles(std::move(argv_strings), env.data(), "/dev/null", w.log, &w.pid);
    if (rc != 0) {
      StopWorkers(workers);
      throw std::runtime_error(std::string("cannot start a worker: ") + std::strerror(rc));
    }
  }
  return workers;
}

// the workers' progress files together, on one line
void ShowProgress(const std::vector<Worker>& workers, int running, Clock::time_point start) {
  harness::AblationProgress total;
  for (const auto& w : workers) {
    std::ifstream in(w.progress);
    int done = 0, of = 0;
    size_t decisions = 0;
    if (in >> done >> of >> decisions) total.runs_done += done, total.runs_total += of, total.decisions += decisions;
  }
  total.last = std::to_string(running) + " of " + std::to_string(workers.size()) + " workers running";
  std::cerr << "\r" << ProgressLine(total, std::chrono::duration<double>(Clock::now() - start).count()) << "\x1b[K" << std::flush;
}

// waits for every worker, showing their progress on a terminal; the index of the first that
// failed (the others are then stopped), or -1
int WaitForWorkers(std::vector<Worker>& workers, bool tty, Clock::time_point start) {
  int running = int(workers.size()), failed = -1;
  while (running > 0 && failed < 0) {
    for (size_t k = 0; k < workers.size(); ++k) {
      Worker& w = workers[k];
      int status = 0;
      if (w.pid <= 0 || waitpid(w.pid, &status, WNOHANG) != w.pid) continue;
      w.pid = -1;
      w.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
      --running;
      if (w.status != 0 && failed < 0) failed = int(k);
    }
    if (failed >= 0) break;
    if (tty) ShowProgress(workers, running, start);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  if (tty) std::cerr << "\n";
  if (failed >= 0) StopWorkers(workers);
  return failed;
}

// the failed worker's own error, as it would have been printed without --jobs (its folder is a
// part of --out, which was left as it was)
void PrintWorkerError(const Worker& w, const fs::path& out) {
  std::ifstream in(w.log);
  std::string log((std::istreambuf_iterator<char>(in)), {});
  const std::string own = w.folder.string();
  for (size_t at; (at = log.find(own)) != std::string::npos;) log.replace(at, own.size(), out.string());
  std::cerr << log;
  if (!log.empty() && log.back() != '\n') std::cerr << "\n";
}

}  // namespace

void DieWithParentIfWorker() {
  const char* parent = std::getenv(kWorkerParentVariable);
  if (!parent || !*parent) return;
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  // the parent may have died before the line above: then this worker is an orphan already
  if (std::to_string(getppid()) != parent) _exit(128 + SIGTERM);
  unsetenv(kWorkerParentVariable);  // the worker's own children (policies) are not workers
}

int RunAblationWorkers(const std::vector<std::string>& args, const harness::AblationOptions& options, int jobs, bool tty) {
  const auto start = Clock::now();
  harness::CheckAblationOutput(options);  // what a worker cannot check: its --out is its own
  const fs::path out = fs::absolute(options.out).lexically_normal();
  // --out is this run's from the start (a second run on it fails now, not at the merge)
  const OutputLock lock(out, options.out.string());
  SweepSiblingsOfEndedProcesses(out, "." + out.filename().string() + ".jobs-");  // what killed runs left
  const fs::path scratch = out.parent_path() / ("." + out.filename().string() + ".jobs-" + std::to_string(getpid()));
  fs::remove_all(scratch);
  fs::create_directories(scratch);
  // the scratch folder goes whatever happens
  struct RemoveScratch {
    fs::path dir;
    ~RemoveScratch() { fs::remove_all(dir); }
  } remove_scratch{scratch};
  std::vector<Worker> workers = StartWorkers(args, options.shard, jobs, scratch);
  if (const int failed = WaitForWorkers(workers, tty, start); failed >= 0) {
    PrintWorkerError(workers[size_t(failed)], options.out);
    return workers[size_t(failed)].status;
  }
  std::vector<fs::path> folders;
  for (const auto& w : workers) folders.push_back(w.folder);
  harness::MergeOptions merge;
  merge.limits = options.json_limits;
  merge.wall_s = std::chrono::duration<double>(Clock::now() - start).count();  // the workers' whole time, start-up included
  const harness::Summary summary = harness::MergeAblation(folders, options.out, merge);
  std::cout << harness::SummaryMarkdown(summary) << "results: " << options.out.string() << "\n";
  return 0;
}

}  // namespace hitf::app
