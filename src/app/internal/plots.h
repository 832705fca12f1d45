// Drawing a results folder's figures with the project's matplotlib tools (tools/plot/*).
#pragma once

#include <filesystem>
#include <string>

namespace hitf::app {

/// Runs tools/plot/`tool` on `input` (a folder or file) with `--out plots_dir` (the ablation's and
/// compare's plots, the studies' ROC, PR and confusion PNGs), under the plotting
/// interpreter ($HITF_PLOT_PYTHON, else the one found at configure time), logging to
/// plots_dir/plot.log. Never throws for the plot's sake: a result is never lost to its figures, and
/// a failure is reported on stderr with the tool's own message. Prints "plots: DIR" on stderr on
/// success (stdout may be a JSON document); an empty log is removed.
void DrawPlots(const std::string& tool, const std::filesystem::path& input, const std::filesystem::path& plots_dir);

}  // namespace hitf::app
