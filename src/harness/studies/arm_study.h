// hitf_harness studies: the arm study (`hitf arm-eval`), which isolates pick-and-place from perception.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "harness/progress.h"

namespace hitf::harness {

/// `hitf arm-eval`: every chosen library object picked and placed at random free targets over the
/// whole desk, on a clear desk and among other objects, with the object poses from ground truth
/// (this isolates the arm from perception) or as perceived (what the arm meets in an episode).
struct ArmEvalOptions {
  std::string scene = "desk_default";
  std::vector<std::string> objects;   // empty: the whole library
  int targets = 10;                   // targets per object and clutter level
  std::vector<int> clutter = {0, 10}; // other objects on the desk
  std::string executor = "arm";
  std::string planner = "RRTConnect";
  uint64_t seed = 1;
  /// "truth": the arm is handed the library's box at the true pose; "perceived": one desk look
  /// before each trial through `perception` and the desk camera's calibrated pose, the arm handed
  /// what it detected (an object not perceived is a trial of status not_seen).
  std::string poses = "truth";
  std::string perception = "embedded";
  std::filesystem::path out;          // eval.json, summary.md, trials.csv
};
/// Runs the trials: per object and clutter level one desk (the object and `clutter` others drawn
/// from the library by the seed, at seeded poses), then `targets` placements, each from the
/// object's starting pose with the arm at home, to a target drawn uniformly over the desk among
/// those that are free (footprint 1 cm clear of the others, inside the workspace margin; the
/// draws that were not are counted), reachable or not. Per clutter level: success, per
/// category and per grasp, every outcome's count, plan time, simulated and wall time (real-time
/// factor), final position and yaw error, and the largest force the arm or the moved object put
/// on another object. Returns eval.json (also written with summary.md and trials.csv when `out`
/// is set).
nlohmann::json EvaluateArm(const ArmEvalOptions& options, const ProgressFn& progress = {});
/// The study's tables as markdown.
std::string ArmEvalMarkdown(const nlohmann::json& eval);

}  // namespace hitf::harness
