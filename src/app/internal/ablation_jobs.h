// hitf ablation's worker processes (--jobs) and its progress line. Private to src/app.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <string>
#include <vector>

#include "harness/experiment.h"

namespace hitf::app {

/// "[12/68 runs] 140 decisions, 1:02 elapsed, ~4:10 left  S3 paper_bob_t1".
std::string ProgressLine(const harness::AblationProgress& progress, double elapsed_s);

/// Writes "runs_done runs_total decisions" to `file` atomically (a worker's progress for --jobs).
void WriteProgressFile(const std::filesystem::path& file, const harness::AblationProgress& progress);

/// Starts `argv` (argv[0] looked up on PATH when it has no slash) with `env`, stdin from /dev/null,
/// stdout into `stdout_file` and stderr into `stderr_file` (the same file: both into it; files are
/// truncated). Returns 0 and sets `pid`, or the errno of posix_spawnp.
int SpawnWithFiles(std::vector<std::string> argv, char* const* env, const std::filesystem::path& stdout_file,
                   const std::filesystem::path& stderr_file, pid_t* pid);

/// The environment variable that tells a worker its parent's process id.
inline constexpr char kWorkerParentVariable[] = "HITF_WORKER_PARENT";

/// In a worker (started by RunAblationWorkers): dies with its parent (SIGTERM when the parent
/// ends, however it ends; at once if it has ended already). Elsewhere it does nothing.
void DieWithParentIfWorker();

/// Runs `options` as `jobs` worker processes of this binary (`hitf ablation ARGS --shard k/jobs
/// --out SCRATCH/worker-k`; ARGS: the command's own arguments without --out, --jobs, --shard and
/// --progress-file), each a shard of `options.shard`, then merges their folders into `options.out`
/// and prints the summary. The scratch folder beside `options.out` is removed at the end, and those
/// of runs that were killed are removed at the start; `options.out` is locked for the whole run. Returns
/// the exit code: 0, or a failed worker's (its message printed, the other workers stopped).
int RunAblationWorkers(const std::vector<std::string>& args, const harness::AblationOptions& options, int jobs, bool tty);

}  // namespace hitf::app
