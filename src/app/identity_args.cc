#include "app/internal/identity_args.h"

#include "app/internal/param_args.h"
#include "harness/experiment_spec.h"

namespace hitf::app {

std::vector<OptionSpec> IdentityOptionSpecs() { return OptionSpecsOf(harness::ExperimentParamGroup("identity"), harness::AblationOptions{}); }

IdentityArgs IdentityArgsFrom(const Args& args) {
  harness::AblationOptions o;
  ApplyArgs(harness::ExperimentParamGroup("identity"), args, o);
  CheckOptions(o);
  return {o.identity, o.identity_setup};
}

}  // namespace hitf::app
