// The perception options shared by ablation, perceive and perception-eval.
#pragma once

#include <vector>

#include "app/internal/args.h"
#include "perception/perception.h"

namespace hitf::app {

/// --perception, --perception-models, --yolo, --yolo-classes, --clip-image, --clip-text, --no-depth-noise:
/// the experiment spec's perception parameters (harness/experiment_spec.h), declared there once.
std::vector<OptionSpec> PerceptionOptionSpecs();

/// What those options say.
struct PerceptionArgs {
  std::string backend;
  std::filesystem::path models_dir;
  perception::OnnxModelFiles onnx;
  bool depth_noise = true;
};
/// Reads them; UsageError or InputError for onnx files given with another backend.
PerceptionArgs PerceptionArgsFrom(const Args& args);

}  // namespace hitf::app
