#include "app/internal/perception_args.h"

namespace hitf::app {

std::vector<OptionSpec> PerceptionOptionSpecs() {
  return {
      {"perception", "NAME", "perception backend: embedded (the project's CNN on depth-plane segments), onnx (your YOLOv5 + CLIP files) or oracle (ground truth)", "embedded"},
      {"perception-models", "DIR", "embedded: a model folder from tools/train_perception (default: assets/models/perception)", ""},
      {"yolo", "FILE", "onnx: a YOLOv5 ONNX (input 1x3xSxS, output 1xNx(5+C))", ""},
      {"yolo-classes", "FILE", "onnx: the detector's class words, one per line", ""},
      {"clip-image", "FILE", "onnx: a CLIP image encoder ONNX (input 1x3xRxR, output 1xD)", ""},
      {"clip-text", "FILE", "onnx: JSON text embeddings of the attribute prompts ({\"color\": {\"red\": [D numbers], ...}, \"shape\": ..., \"material\": ...})", ""},
      {"no-depth-noise", "", "render the desk camera's depth without a structured-light camera's errors", ""},
  };
}

PerceptionArgs PerceptionArgsFrom(const Args& args) {
  PerceptionArgs p;
  p.backend = args.Require("perception");
  if (auto v = args.Get("perception-models")) p.models_dir = *v;
  const std::pair<const char*, std::filesystem::path*> files[] = {
      {"yolo", &p.onnx.detector}, {"yolo-classes", &p.onnx.detector_classes}, {"clip-image", &p.onnx.clip_image}, {"clip-text", &p.onnx.clip_text}};
  for (const auto& [name, path] : files) {
    if (auto v = args.Get(name)) {
      if (p.backend != "onnx") throw UsageError(std::string("--") + name + " is for --perception onnx");
      *path = *v;
    }
  }
  if (!p.models_dir.empty() && p.backend != "embedded") throw UsageError("--perception-models is for --perception embedded");
  p.depth_noise = !args.Flag("no-depth-noise");
  return p;
}

}  // namespace hitf::app
