// The identity options shared by ablation, enroll and identity-eval.
#pragma once

#include <vector>

#include "app/internal/args.h"
#include "identity/identity.h"

namespace hitf::app {

/// --identity, --identity-models, --yunet, --sface, --identity-metric, --identity-threshold,
/// --identity-best-of, --vote-window, --vote-threshold, --vote-floor: the experiment spec's identity
/// parameters (harness/experiment_spec.h), declared there once.
std::vector<OptionSpec> IdentityOptionSpecs();

/// What those options say.
struct IdentityArgs {
  std::string backend;
  identity::IdentitySetup setup;  // model files, vote, matcher override (no truth)
};
/// Reads them; UsageError or InputError for files given with another backend, or a malformed number.
IdentityArgs IdentityArgsFrom(const Args& args);

}  // namespace hitf::app
