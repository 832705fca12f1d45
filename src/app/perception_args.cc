#include "app/internal/perception_args.h"

#include "app/internal/param_args.h"
#include "harness/experiment_spec.h"

namespace hitf::app {

std::vector<OptionSpec> PerceptionOptionSpecs() {
  return OptionSpecsOf(harness::ExperimentParamGroup("perception"), harness::AblationOptions{});
}

PerceptionArgs PerceptionArgsFrom(const Args& args) {
  harness::AblationOptions o;
  ApplyArgs(harness::ExperimentParamGroup("perception"), args, o);
  CheckOptions(o);
  return {o.perception, o.perception_models, o.onnx_files, o.depth_noise};
}

}  // namespace hitf::app
