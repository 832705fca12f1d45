// hitf_harness: the people the face camera sees (profiles' users and synthetic identities), and enrollment with consent.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "harness/users.h"
#include "identity/identity.h"
#include "sim/sim.h"

namespace hitf::harness {

/// A world for the face camera alone: the scene's desk with one object parked off it and the user
/// seated, with its renderer. Throws std::runtime_error when no GL renderer can be had.
struct FaceStage {
  std::optional<sim::World> world;
  std::unique_ptr<sim::Renderer> renderer;
  explicit FaceStage(const std::string& scene = "desk_default");
};

/// Someone whose face the face camera sees: a profile's user or a synthetic identity.
struct FaceSubject {
  std::string user_id;
  std::string split;            // "train" | "dev" | "test" for synthetic identities; the profile's split otherwise
  sim::FaceAppearance face;
  std::string looks_like;       // a synthetic look-alike: the identity whose skin, hair and glasses it shares
  bool consent_biometric = true;
};

/// `count` synthetic identities of a split ("train": for training the embedder; "dev": for choosing
/// thresholds; "test": for reporting), drawn from disjoint seed ranges. Every fourth one looks like
/// the one before it (same skin, hair and glasses; its own features). Deterministic.
std::vector<FaceSubject> SyntheticIdentities(std::string_view split, int count);
/// The face subjects of user profiles.
std::vector<FaceSubject> FaceSubjectsOf(const std::map<std::string, UserProfile>& users);

/// The spread of enrollment frames: the person looks at the camera (small turns), no occluder, eyes open.
sim::FaceVariation EnrollmentVariation();

/// The face camera's frame (RGB, with the world's current face conditions) as the identifier takes it.
identity::FaceFrame FaceFrameOf(sim::World& world, sim::Renderer& renderer);

/// Renders `frames` enrollment frames of `face` in `world` (seating the user, then restoring the
/// seat and the face as they were) and embeds them; frames with no face found are skipped.
std::vector<std::vector<float>> EnrollmentEmbeddings(sim::World& world, sim::Renderer& renderer, identity::Identifier& identifier,
                                                     const sim::FaceAppearance& face, int frames, uint64_t seed);

/// `hitf enroll`: enrollment into a store.
struct EnrollOptions {
  std::filesystem::path db;
  std::string user;                 // the user id (a profile's user_id must agree when the profile names one)
  std::filesystem::path profile;    // the person: their face and their consent
  int frames = 10;
  std::string identity = "embedded";
  identity::IdentitySetup setup;    // the backend's model files
  uint64_t seed = 1;
};
/// What enrollment did.
struct EnrollResult {
  std::string user, model;
  bool consent_biometric = false;  // the consent recorded now
  bool consent_stated = false;     // whether the profile stated it ("consent": {"biometric": ...})
  int frames = 0, faces_found = 0, templates_stored = 0, templates_total = 0;
};
/// Adds the user if absent, records the consent the profile states (opt-in: a new person without a
/// stated answer consents to nothing; an unstated answer leaves the recorded one) and, only with
/// biometric consent, stores one template per frame whose face was found. Without consent nothing
/// is rendered or stored (and templates stored earlier are deleted, as withdrawing consent does).
EnrollResult Enroll(const EnrollOptions& options);

}  // namespace hitf::harness
