// The backends' constructors, for the factory table in perception.cc (private to hitf_perception).
#pragma once

#include <memory>

#include "perception/perception.h"

namespace hitf::perception::internal {

/// The embedded backend: depth-plane segmentation, then the project's CNN (models_dir, or
/// assets/models/perception). InputError naming the file for a missing or malformed model.
std::unique_ptr<Perception> MakeEmbeddedPerception(const PerceptionSetup& setup);
/// The onnx backend: the user's YOLOv5 and CLIP files. InputError naming the file and the reason.
std::unique_ptr<Perception> MakeOnnxPerception(const PerceptionSetup& setup);
/// The oracle: ground truth from setup.truth (InputError when it has none).
std::unique_ptr<Perception> MakeOraclePerception(const PerceptionSetup& setup);

}  // namespace hitf::perception::internal
