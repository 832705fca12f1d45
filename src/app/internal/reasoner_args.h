// The reasoner options shared by every subcommand that builds a reasoner (place, ablation,
// textbench): one list of flags and one way to read them.
#pragma once

#include <vector>

#include "app/internal/args.h"
#include "reasoning/reasoning.h"

namespace hitf::app {

/// --backend, --reasoner-config, --llm-url, --llm-model, --llm-cache, --llm-cache-mode, --replay,
/// --prompt-template and --no-fallback (the caller adds MaxInputOption(), which the config and
/// replay files obey).
std::vector<OptionSpec> ReasonerOptionSpecs();
/// The reasoner options those flags give, over the --reasoner-config file's (InputError naming
/// the file when it is malformed; unknown backends are refused when the reasoner is built).
reasoning::ReasonerOptions ReasonerOptionsFromArgs(const Args& args, const reasoning::ReasonerOptions& base = {});

}  // namespace hitf::app
