// What the parts of one episode run share: the script and its users, the world and its renderer,
// the system under test (pipeline, store, executor), who sits, and the result being recorded.
// Owned by the run; its parts (sensing, recorder, simulated user, decision loop) hold a reference.
#pragma once

#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include <Eigen/Geometry>

#include "harness/episode.h"
#include "harness/scripts.h"
#include "harness/users.h"
#include "memory/memory.h"
#include "pipeline/pipeline.h"
#include "planning/planning.h"
#include "sim/sim.h"

namespace hitf::harness::internal {

/// The state of one episode run.
struct EpisodeState {
  EpisodeState(const EpisodeScript& script, const std::map<std::string, UserProfile>& users, const RunOptions& options,
               const sim::ObjectLibrary& library)
      : script(script), users(users), options(options), library(library),
        base_seed(script.seed ^ (options.seed * 0x9E3779B97F4A7C15ull)), world_seed(SubSeed(base_seed, "harness.world")) {}

  const EpisodeScript& script;
  const std::map<std::string, UserProfile>& users;
  const RunOptions& options;
  const sim::ObjectLibrary& library;
  const uint64_t base_seed;   // the script's seed mixed with the run's: every sub-seed derives from it
  const uint64_t world_seed;  // the world's (and its depth noise's)

  std::optional<sim::World> world;
  std::unique_ptr<sim::Renderer> renderer;
  std::optional<memory::Store> store;  // β, where the config has one (S3)
  std::optional<pipeline::DecisionPipeline> pipeline;
  std::unique_ptr<planning::Executor> executor;
  std::optional<Eigen::Isometry3d> desk_camera_pose;  // calibrated (the arm), or none: the true one (kinematic)
  std::optional<std::string> seated;                  // who sits (ground truth)
  std::set<std::string> added_this_task;              // objects an `add` step put on the desk in this task
  EpisodeResult result;

  /// Whether this config keeps a per-user history (β): S3.
  bool HasStore() const { return options.config == reasoning::AblationConfig::kS3; }
  /// The config's name in the results ("S3", "S3_oracle_identity").
  std::string ConfigLabel() const {
    return options.config_label.empty() ? std::string(reasoning::AblationConfigName(options.config)) : options.config_label;
  }
  /// A file name for this run's outputs: "<episode>_seed<N>[_<lighting>]" + `suffix`.
  std::string RunFileName(const std::string& suffix) const {
    return script.name + "_seed" + std::to_string(options.seed) + (options.lighting ? "_" + *options.lighting : "") + suffix;
  }
  /// Logs an event line at the current simulated time ("12.5 grace corrects 2 object(s)").
  void Event(const std::string& what) { result.events.push_back(Clock(world->time_s()) + " " + what); }

  /// A region letter as text ("" for none).
  static std::string Letter(char c) { return c ? std::string(1, c) : std::string(); }
  /// Simulated time as text with one decimal.
  static std::string Clock(double t) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f", t);
    return buf;
  }
};

}  // namespace hitf::harness::internal
