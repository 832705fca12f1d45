#include "app/internal/plots.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>

#include "app/internal/ablation_jobs.h"
#include "common/common.h"

extern "C" char** environ;

namespace hitf::app {

void DrawPlots(const std::string& tool_name, const std::filesystem::path& input, const std::filesystem::path& plots_dir) {
  const char* env = std::getenv("HITF_PLOT_PYTHON");
  const std::string python = env && *env ? env : HITF_PLOT_PYTHON;
  const std::string tool = (DataRoot() / "tools" / "plot" / tool_name).string();
  const std::filesystem::path log = plots_dir / "plot.log";
  std::filesystem::create_directories(plots_dir);
  pid_t pid = -1;
  const int rc = SpawnWithFiles({python, tool, input.string(), "--out", plots_dir.string()}, environ, log, log, &pid);
  int status = -1;
  if (rc == 0) waitpid(pid, &status, 0);
  if (rc == 0 && WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    std::error_code ec;
    if (std::filesystem::file_size(log, ec) == 0) std::filesystem::remove(log, ec);  // kept only when the tool noted something
    std::cerr << "plots: " << plots_dir.string() << "\n";  // stdout may be a JSON document
    return;
  }
  std::ifstream in(log);
  std::stringstream said;
  said << in.rdbuf();
  std::cerr << "hitf: no plots (" << python << " " << tool << ": "
            << (rc != 0 ? std::string("cannot start it: ") + std::strerror(rc) : said.str().empty() ? "failed" : said.str()) << ")\n";
}

}  // namespace hitf::app
