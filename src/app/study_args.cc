#include "app/internal/study_args.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <iostream>

#include "common/common.h"

extern char** environ;

namespace hitf::app {

harness::ProgressFn Progress(const char* command) {
  const bool tty = isatty(STDERR_FILENO);
  return [tty, command](int done, int total, const std::string& what) {
    if (tty) std::cerr << "\r" << command << ": [" << done << "/" << total << "] " << what << "\x1b[K" << (done == total ? "\n" : "") << std::flush;
    else if (done == total || done % 100 == 0) std::cerr << command << ": [" << done << "/" << total << "] " << what << "\n";
  };
}

void RunPlotTool(const std::string& tool, const std::filesystem::path& out, const char* command) {
  const auto script = DataRoot() / "tools" / tool;
  if (!std::filesystem::exists(script)) return;
  const std::string script_s = script.string(), out_s = out.string();
  char* argv[] = {const_cast<char*>("/usr/bin/python3"), const_cast<char*>(script_s.c_str()), const_cast<char*>(out_s.c_str()), nullptr};
  pid_t pid = 0;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv, environ) != 0) {
    std::cerr << command << ": no plots (cannot run /usr/bin/python3)\n";
    return;
  }
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) std::cerr << command << ": no plots (tools/" << tool << " failed; the tables are written)\n";
}

}  // namespace hitf::app
