// The ablation grid's shards: "K/N", or the index of a Slurm array task or a Kubernetes Indexed Job.
#include <charconv>
#include <cstdlib>
#include <optional>

#include "harness/experiment.h"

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
      // a stepped array (--array=0-8:2) numbers its tasks min, min + step, ...
      const int step = env("SLURM_ARRAY_TASK_STEP") ? number(*env("SLURM_ARRAY_TASK_STEP"), "$SLURM_ARRAY_TASK_STEP") : 1;
      const int task = number(*id, "$SLURM_ARRAY_TASK_ID");
      if (step < 1 || task < min || (task - min) % step != 0) {
        throw InputError(field, "SLURM_ARRAY_TASK_ID", "task " + std::to_string(task) + " is not min + k * step (" + std::to_string(min) +
                                                           " + k * " + std::to_string(step) + "); for an array of listed ids give --shard K/N");
      }
      s.index = (task - min) / step + 1;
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

}  // namespace hitf::harness
