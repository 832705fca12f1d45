// hitf ablation's worker processes (--jobs) and its progress line. Private to src/app.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "harness/harness.h"

namespace hitf::app {

/// "[12/68 runs] 140 decisions, 1:02 elapsed, ~4:10 left  S3 paper_bob_t1".
std::string ProgressLine(const harness::AblationProgress& progress, double elapsed_s);

/// Writes "runs_done runs_total decisions" to `file` atomically (a worker's progress for --jobs).
void WriteProgressFile(const std::filesystem::path& file, const harness::AblationProgress& progress);

/// Runs `options` as `jobs` worker processes of this binary (`hitf ablation ARGS --shard k/jobs
/// --out SCRATCH/worker-k`; ARGS: the command's own arguments without --out, --jobs, --shard and
/// --progress-file), each a shard of `options.shard`, then merges their folders into `options.out`
/// and prints the summary. The scratch folder beside `options.out` is removed at the end. Returns
/// the exit code: 0, or a failed worker's (its message printed, the other workers stopped).
int RunAblationWorkers(const std::vector<std::string>& args, const harness::AblationOptions& options, int jobs, bool tty);

}  // namespace hitf::app
