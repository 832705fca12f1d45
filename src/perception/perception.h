// hitf_perception: what the system sees on the desk. A Perception backend turns one RGB-D frame of
// the desk camera into detections (a track label, the detector's class word, the attribute head's
// colour, shape and material with confidences, 3-D position, footprint, image box). Backends:
//   embedded  the default: depth-plane segmentation of the desk top, then a small CNN made by the
//             project (tools/train_perception, on the simulator's own renders) that names each
//             segment's class, colour, shape and material, run through OpenCV DNN
//   onnx      user-supplied YOLOv5 detector and CLIP image encoder ONNX files (the paper's models)
//   oracle    ground truth (segmentation labels and library attributes) handed in through its
//             constructor, for isolating a policy from perception errors
// Backends see frames and the desk geometry only; this module never includes the simulator.
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "geometry/geometry.h"

namespace hitf::perception {

/// One RGB-D frame of the desk camera, as a camera driver gives it.
struct RgbdFrame {
  geometry::CameraModel camera;  // intrinsics and T_world_cam
  double sim_time_s = 0;
  cv::Mat rgb;      // CV_8UC3, RGB channel order, row 0 at the top
  cv::Mat depth_m;  // CV_32FC1, metres along the optical axis; 0 where there was no return
};

/// One detected object.
struct Detection {
  std::string label;                          // a track id unique in the observation; never shown to a reasoner
  std::string class_name;                     // the detector's class word ("cup", "glasses case")
  std::map<std::string, std::string> tags;    // the attribute head's Top-1 color, shape, material
  std::map<std::string, double> tag_confidence;  // the attribute head's probability of each Top-1 tag
  Eigen::Vector3d position_world_m = Eigen::Vector3d::Zero();  // footprint centre on the desk top (world frame)
  geometry::Footprint footprint;              // the oriented rectangle the object covers on the desk
  double height_m = 0;                        // its top above the desk top (the 98th percentile of its points)
  std::array<double, 4> bbox_px{};            // u0, v0, u1, v1 in the desk image (inclusive pixel bounds)
  int pixels = 0;                             // image pixels of the object's mask
  double confidence = 1;                      // the detector's confidence in the class word
};

/// What one look at the desk gave.
struct Observation {
  double sim_time_s = 0;
  std::vector<Detection> detections;  // sorted by label
  double elapsed_ms = 0;              // wall clock of detecting (the frame's rendering excluded)
};

/// A perception backend. Observe never throws for what a frame shows (a frame of the wrong type
/// or size is misuse: std::invalid_argument); one thread at a time. A backend may keep state from
/// one look to the next (the embedded backend keeps its namesakes' numbers), so one instance
/// watches one camera.
class Perception {
 public:
  virtual ~Perception() = default;
  virtual std::string_view name() const = 0;
  /// Detects the objects on the desk in one frame.
  virtual Observation Observe(const RgbdFrame& frame) = 0;
};

// ---------------------------------------------------------------------------------------------
// Ground truth, for the oracle only

/// The true attributes of one object, as the object library gives them.
struct ObjectTruth {
  std::string name;        // the library name (the oracle's track label)
  std::string class_name;  // the category as a class word ("glasses case")
  std::string color, shape, material;
};

/// The ground truth of one frame: segmentation labels (CV_32SC1, an index into
/// OracleTruth::label_names, 0 = background) and noise-free depth (CV_32FC1, metres).
struct TruthFrame {
  cv::Mat labels, depth_m;
};

/// What the oracle is handed: per frame, its ground truth, and the objects by label name. Names
/// that are not objects (desk, arm, user) are ignored.
struct OracleTruth {
  std::function<TruthFrame(const RgbdFrame& frame)> truth_of;
  std::vector<std::string> label_names;
  std::map<std::string, ObjectTruth> objects;
};

// ---------------------------------------------------------------------------------------------
// Backends

/// The ONNX backend's user files (the paper's models). Empty paths are an InputError.
struct OnnxModelFiles {
  std::filesystem::path detector;         // YOLOv5 ONNX: input 1x3xSxS, output 1xNx(5+C)
  std::filesystem::path detector_classes; // text file: one class word per line, in output order
  std::filesystem::path clip_image;       // CLIP image encoder ONNX: input 1x3xRxR, output 1xD
  std::filesystem::path clip_text;        // JSON: {"color": {"red": [D floats], ...}, "shape": {...}, "material": {...}}
  double score_threshold = 0.25, nms_iou = 0.45;
};

/// Everything a backend may be built with.
struct PerceptionSetup {
  geometry::Desk desk;                   // the desk top the objects stand on (scene knowledge, not ground truth)
  std::filesystem::path models_dir;      // embedded: the trained models (empty: assets/models/perception)
  OnnxModelFiles onnx;                   // onnx: the user's files
  std::optional<OracleTruth> truth;      // oracle only
};

/// One segment the embedded backend would classify, with the CNN input it would build for it
/// (kEmbeddedCropChannels x kEmbeddedCropSize x kEmbeddedCropSize floats). For making training data
/// through exactly the code that runs at inference (`hitf dataset`).
struct EmbeddedCandidate {
  cv::Rect box;          // in the frame
  cv::Mat mask;          // CV_8UC1 of box's size, 255 inside
  Detection anchored;    // position, footprint, bbox and pixels (no class or tags yet)
  std::vector<float> crop;
};
inline constexpr int kEmbeddedCropSize = 64, kEmbeddedCropChannels = 6;
/// The embedded backend's candidates in one frame (segments that anchor on the desk).
std::vector<EmbeddedCandidate> EmbeddedCandidates(const RgbdFrame& frame, const geometry::Desk& desk);

/// Intersection over union of two footprints (oriented rectangles), in 0..1; 0 where either is empty.
double FootprintIoU(const geometry::Footprint& a, const geometry::Footprint& b);

/// Backend names, default first.
std::vector<std::string> PerceptionBackendNames();
/// The default backend's name ("embedded").
std::string DefaultPerceptionBackend();
/// Builds a backend by name; InputError naming the valid ones for an unknown name, naming the file
/// and the reason for a missing or malformed model file, and for an oracle without truth.
std::unique_ptr<Perception> MakePerception(std::string_view name, const PerceptionSetup& setup);
/// Whether the named backend is an oracle that reads ground truth (PerceptionSetup::truth), which
/// only a harness that owns the world can give; InputError for an unknown name.
bool PerceptionNeedsGroundTruth(std::string_view name);

}  // namespace hitf::perception
