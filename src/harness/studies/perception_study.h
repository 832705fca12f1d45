// hitf_harness studies: randomized desks for training data, and the recognition study (the paper's Tables 1-2).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "harness/progress.h"
#include "perception/perception.h"

namespace hitf::harness {

/// How randomized desks are drawn: a random subset of the library on the desk at random poses, the
/// lighting's intensity and colour, the camera's pose, the desk top's colour and texture scale.
struct RandomDeskOptions {
  std::string scene = "desk_default";
  int min_objects = 3, max_objects = 12;
  bool vary_lighting = true;   // false: the named presets only (the recognition study's bright and dim)
  double camera_jitter_m = 0.02, camera_jitter_deg = 1.5;
  bool depth_noise = true;     // the structured-light camera's errors
  std::optional<std::array<int, 2>> desk_camera_size;  // the desk camera's width and height instead of the scene's
};

/// `hitf dataset`: randomized desk frames with labels for training a detector.
struct DatasetOptions {
  RandomDeskOptions desk;
  int frames = 100;
  uint64_t seed = 1;
  std::vector<std::string> lighting;  // presets to draw around (empty: all of the scene's)
  std::filesystem::path out;
};

/// Renders the frames and writes, into options.out (staged; replaced whole): images/NNNNNN.png
/// (RGB), depth/NNNNNN.png (uint16 mm, the camera's errors included), labels/NNNNNN.txt (YOLO: class
/// cx cy w h, normalized), annotations.json (COCO: boxes, polygon masks, and color/shape/material
/// attributes per annotation), crops/ (the embedded CNN's inputs for every candidate segment,
/// labelled by ground truth or "background": crops.npy uint8 [N,6,64,64], crops.jsonl, vocab.json)
/// and dataset.json (seed, frames, options, classes). Returns dataset.json's content.
nlohmann::json WriteDataset(const DatasetOptions& options, const ProgressFn& progress = {});

/// `hitf perception-eval`: the recognition study (the paper's Tables 1-2) on randomized desks.
struct PerceptionEvalOptions {
  RandomDeskOptions desk;
  int frames = 100;                   // per lighting
  uint64_t seed = 1000003;            // far from any training seed: scenes never used in training
  std::vector<std::string> lighting = {"bright", "dim"};
  std::string perception = "embedded";
  std::filesystem::path perception_models;
  perception::OnnxModelFiles onnx_files;
  std::filesystem::path out;          // eval.json, summary.md, pr_curve.csv, confusion_*.csv (+ PNGs by tools/plot/perception)
};

/// Runs perception on every frame and scores it against ground truth: per-class precision and
/// recall at the operating point, the precision-recall curve, the confusion matrix, attribute
/// accuracy per attribute, position error and time per frame, per lighting. A detection matches
/// the object whose true footprint holds its position. Returns eval.json's content.
nlohmann::json EvaluatePerception(const PerceptionEvalOptions& options, const ProgressFn& progress = {});
/// The eval's tables as markdown.
std::string PerceptionEvalMarkdown(const nlohmann::json& eval);

}  // namespace hitf::harness
