#include "app/internal/study_args.h"

#include <unistd.h>

#include <iostream>

namespace hitf::app {

harness::ProgressFn Progress(const char* command) {
  const bool tty = isatty(STDERR_FILENO);
  return [tty, command](int done, int total, const std::string& what) {
    if (tty) std::cerr << "\r" << command << ": [" << done << "/" << total << "] " << what << "\x1b[K" << (done == total ? "\n" : "") << std::flush;
    else if (done == total || done % 100 == 0) std::cerr << command << ": [" << done << "/" << total << "] " << what << "\n";
  };
}

}  // namespace hitf::app
