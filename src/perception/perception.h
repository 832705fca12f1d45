// hitf_perception: what the system sees on the desk. A Perception backend turns the desk camera
// into detections (a track label, the detector's class word, the attribute head's colour, shape
// and material, 3-D position, image box). Backends: oracle (ground truth read through the
// rendered segmentation and depth frames). The pipeline sees only
// Detection values, so a learned backend drops in without changing it.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "sim/sim.h"

namespace hitf::perception {

/// One detected object.
struct Detection {
  std::string label;                          // a track id unique in the scene (the oracle: the library name); never shown to a reasoner
  std::string class_name;                     // the detector's class word ("cup", "glasses case")
  std::map<std::string, std::string> tags;    // the attribute head's Top-1 color, shape, material
  Eigen::Vector3d position_world_m = Eigen::Vector3d::Zero();  // footprint centre on the desk top (world frame)
  sim::Footprint footprint;                   // the oriented rectangle the object covers on the desk
  std::array<double, 4> bbox_px{};            // u0, v0, u1, v1 in the desk image
  int pixels = 0;                             // segmentation pixels seen
  double confidence = 1;
};

/// What one look at the desk gave.
struct Observation {
  double sim_time_s = 0;
  std::vector<Detection> detections;  // sorted by label
  double elapsed_ms = 0;              // wall clock of rendering and detecting
};

/// A perception backend. Observe never throws for what the scene shows; one thread at a time.
class Perception {
 public:
  virtual ~Perception() = default;
  virtual std::string_view name() const = 0;
  /// Looks at the desk through the `desk_rgbd` camera of `world` with `renderer`.
  virtual Observation Observe(const sim::World& world, sim::Renderer& renderer) = 0;
};

/// Backend names, default first.
std::vector<std::string> PerceptionBackendNames();
/// Builds a backend by name; InputError naming the valid ones otherwise.
std::unique_ptr<Perception> MakePerception(std::string_view name);

}  // namespace hitf::perception
