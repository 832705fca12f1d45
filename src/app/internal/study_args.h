// What the study commands share: progress on stderr.
#pragma once

#include <filesystem>
#include <string>

#include "harness/progress.h"

namespace hitf::app {

/// Progress on stderr: one updating line on a terminal, a line per 100 steps otherwise.
harness::ProgressFn Progress(const char* command);

}  // namespace hitf::app
