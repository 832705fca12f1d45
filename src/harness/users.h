// hitf_harness: the simulated users, with the hidden placement rules only the user and the rater read.
#pragma once

#include <filesystem>
#include <optional>
#include <map>
#include <string>
#include <vector>

#include "common/common.h"
#include "sim/sim.h"

namespace hitf::harness {

/// One rule of a user's hidden preference: every listed attribute must match (category, color,
/// shape, material, function, name); an empty `when` matches anything.
struct PlacementRule {
  std::map<std::string, std::string> when;
  char region = 'E';
};

/// A simulated user (scenes/users/*.json). The system under test never reads this: only the
/// simulated user (when arranging) and the rater do.
struct UserProfile {
  std::string user_id, display_name;
  sim::FaceAppearance face;
  std::vector<PlacementRule> rules;  // first match wins; the last rule matches anything
  double arrange_jitter_m = 0.02;    // spread of where the user puts things inside a region
  // "consent": {"history": ..., "biometric": ...}: what the person agrees to, when the profile says
  // it. `hitf enroll` records only what is stated (a template only with "biometric": true, and an
  // unstated answer never overrides one recorded before). In an experiment, an unstated answer is
  // what the experiment's spec says of its participants (participants_consent, recorded in run.json).
  std::optional<bool> consent_history, consent_biometric;
  std::string source;                // the file it came from
  std::string split;                 // "dev" or "test": the folder it came from (scenes/users/dev/...); "" elsewhere

  /// Reads and validates a profile; InputError naming the file and field (unknown keys or
  /// attributes, a region outside A-I, no catch-all last rule).
  /// In an experiment: consent to keeping a history (stated, else `recruited`: the spec's participants_consent).
  bool SimulatedConsentHistory(bool recruited = true) const { return consent_history.value_or(recruited); }
  /// In an experiment: consent to face templates (stated, else `recruited`).
  bool SimulatedConsentBiometric(bool recruited = true) const { return consent_biometric.value_or(recruited); }
  static UserProfile FromJsonFile(const std::filesystem::path& path, const JsonLimits& limits = {});
  /// The region this user wants the object in.
  char PreferredRegion(const sim::ObjectInfo& object) const;
  /// The index of the first rule that matches the object (the rule that places it).
  size_t RuleIndex(const sim::ObjectInfo& object) const;
};

/// Loads one profile file, or every *.json in a folder and in its subfolders dev/ and test/
/// (sorted); a profile in dev/ or test/ gets that split. InputError on duplicates.
std::map<std::string, UserProfile> LoadUsers(const std::filesystem::path& file_or_dir, const JsonLimits& limits = {});

}  // namespace hitf::harness
