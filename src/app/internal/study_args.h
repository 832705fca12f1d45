// What the study commands share: progress on stderr and the plotting tools.
#pragma once

#include <filesystem>
#include <string>

#include "harness/progress.h"

namespace hitf::app {

/// Progress on stderr: one updating line on a terminal, a line per 100 steps otherwise.
harness::ProgressFn Progress(const char* command);

/// Runs tools/<tool> OUT with /usr/bin/python3 (matplotlib PNGs); a missing Python or plotting
/// library only costs the PNGs, which `command` says on stderr.
void RunPlotTool(const std::string& tool, const std::filesystem::path& out, const char* command);

}  // namespace hitf::app
