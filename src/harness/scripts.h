// hitf_harness: episode scripts (scenes/episodes/*.json), the steps a simulated user acts out.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "common/common.h"
#include "harness/users.h"
#include "sim/sim.h"

namespace hitf::harness {

/// What a step of a script does (the list of kinds is written here and in StepKindName's table
/// alone). arrive: a user sits down and starts a task; swap: a user takes the seat from the seated
/// one with no new task (an unannounced change of user); leave; arrange (optionally `objects`:
/// brought from off the desk and arranged); clear: the user packs everything away; scatter
/// (fraction); add (object); remove (object); lighting (preset); wait (seconds); tidy; correct:
/// after a tidy, the seated user moves what they rate 2 or less to where they want it.
enum class StepKind { kArrive, kSwap, kLeave, kArrange, kClear, kScatter, kAdd, kRemove, kLighting, kWait, kTidy, kCorrect };
/// The step's name in a script's "do" ("arrive", ...).
std::string_view StepKindName(StepKind kind);
/// The kind named `name`; InputError(file, field, "unknown step ... (valid: ...)") otherwise.
StepKind ParseStepKind(std::string_view name, const std::string& file, const std::string& field);

/// One step of a script. Kinds: arrive (user: sits down and starts a task), swap (user: takes the
/// seat from the seated user with no new task, an unannounced change of user), leave, arrange (optionally `objects`: brought from
/// off the desk and arranged), clear (the user packs everything away), scatter (fraction), add
/// (object), remove (object), lighting (preset), wait (seconds), tidy, correct (after a tidy, the
/// seated user moves what they rate 2 or less to where they want it).
struct EpisodeStep {
  StepKind kind = StepKind::kWait;
  std::string user, object, preset;
  std::vector<std::string> objects;  // arrange: objects the user brings to the desk and puts in place
  double fraction = 0, seconds = 0;
  bool earlier_session = false;      // part of a session before the trial, which only β keeps: runs without β skip it
  int session = 0;                   // the sessions protocol: which session (1-based) the step belongs to
};

/// A scripted episode (scenes/episodes/*.json).
struct EpisodeScript {
  std::string name, scene = "desk_default", lighting = "bright";
  uint64_t seed = 0;
  std::vector<std::string> objects;  // on the desk at the start
  std::vector<EpisodeStep> steps;
  /// The people enrolled before the episode (their consent recorded, templates with biometric
  /// consent), whether or not they sit; empty: everyone who arrives or swaps in (a script's own
  /// people). Whoever sits and is not among them is a stranger to the robot.
  std::vector<std::string> enrolled;
  std::string source;

  /// Reads and validates a script against the users and the object library; errors name the
  /// file, the step index and the valid choices (unknown step kind, user or object; tidy with
  /// nobody seated; adding an object already on the desk; ...).
  static EpisodeScript FromJsonFile(const std::filesystem::path& path, const std::map<std::string, UserProfile>& users,
                                    const sim::ObjectLibrary& library, const JsonLimits& limits = {});
  /// Every object the episode ever puts on the desk (the start set, then added or arranged ones).
  std::vector<std::string> AllObjects() const;
};

/// Loads one script or every *.json in a folder (sorted by file name).
std::vector<EpisodeScript> LoadEpisodes(const std::filesystem::path& file_or_dir, const std::map<std::string, UserProfile>& users,
                                        const sim::ObjectLibrary& library, const JsonLimits& limits = {});

}  // namespace hitf::harness
