// The people the face camera sees: synthetic identities of disjoint splits, profiles' users, and
// consent-gated enrollment.
#include <algorithm>
#include <random>

#include "harness/faces.h"
#include "memory/memory.h"

namespace hitf::harness {
namespace {

// disjoint seed ranges per split: an identity of one split is never drawn in another
uint64_t SplitSeedBase(std::string_view split) {
  if (split == "train") return 1'000'000;
  if (split == "dev") return 2'000'000;
  if (split == "test") return 3'000'000;
  throw InputError("--synthetic", "", "unknown split '" + std::string(split) + "' (valid: train, dev, test)");
}

}  // namespace

FaceStage::FaceStage(const std::string& scene) {
  const auto manifest = sim::SceneManifest::Resolve(scene);
  static const sim::ObjectLibrary library = sim::ObjectLibrary::LoadDefault();
  sim::WorldOptions wo;
  wo.objects = {{manifest.objects.front().name, std::nullopt, std::nullopt, true}};  // one object, parked
  wo.user_present = true;
  wo.settle_s = 0;
  world.emplace(sim::World::Build(manifest, library, wo));
  renderer = sim::Renderer::Create(*world, sim::GlBackendFromEnvironment());
  if (renderer->backend() == sim::GlBackend::kNone) throw std::runtime_error("faces need a GL renderer; got none");
}

std::vector<FaceSubject> SyntheticIdentities(std::string_view split, int count) {
  const uint64_t base = SplitSeedBase(split);
  std::vector<FaceSubject> out;
  for (int i = 0; i < count; ++i) {
    FaceSubject s;
    char id[32];
    std::snprintf(id, sizeof id, "%s_%03d", std::string(split).c_str(), i);
    s.user_id = id;
    s.split = std::string(split);
    if (i % 4 == 3) {
      s.face = sim::LookAlikeFace(out.back().face, base + uint64_t(i));
      s.looks_like = out.back().user_id;
    } else {
      s.face = sim::SyntheticFace(base + uint64_t(i));
    }
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<FaceSubject> FaceSubjectsOf(const std::map<std::string, UserProfile>& users) {
  std::vector<FaceSubject> out;
  for (const auto& [id, u] : users) out.push_back({id, u.split, u.face, "", u.SimulatedConsentBiometric()});
  return out;
}

sim::FaceVariation EnrollmentVariation() {
  sim::FaceVariation v;
  v.max_yaw_deg = 12;
  v.max_pitch_deg = 6;
  v.p_smile = 0.3;
  v.p_mouth_open = 0;
  v.p_blink = 0;
  v.p_glasses_off = 0;
  v.p_occluded = 0;
  return v;
}

identity::FaceFrame FaceFrameOf(sim::World& world, sim::Renderer& renderer) {
  const sim::Frame f = renderer.Render(world, "face", {true, false, false});
  if (f.rgb.empty()) throw std::runtime_error("face identity needs a GL renderer (face-camera frames); got none");
  return {f.rgb, f.sim_time_s};
}

std::vector<std::vector<float>> EnrollmentEmbeddings(sim::World& world, sim::Renderer& renderer, identity::Identifier& identifier,
                                                     const sim::FaceAppearance& face, int frames, uint64_t seed) {
  const bool was_present = world.user_present();
  const sim::FaceAppearance appearance = world.face_appearance();
  const sim::FaceConditions conditions = world.face_conditions();
  world.SetFaceAppearance(face);
  world.SetUserPresent(true);
  std::mt19937_64 rng(SubSeed(seed, "identity.enroll"));
  std::vector<std::vector<float>> out;
  for (int i = 0; i < frames; ++i) {
    world.SetFaceConditions(sim::SampleFaceConditions(rng, EnrollmentVariation()));
    if (auto e = identifier.Embed(FaceFrameOf(world, renderer))) out.push_back(std::move(e->vector));
  }
  world.SetFaceAppearance(appearance);
  world.SetUserPresent(was_present);
  world.SetFaceConditions(conditions);
  return out;
}

EnrollResult Enroll(const EnrollOptions& options) {
  if (options.frames < 1 || options.frames > 1000) throw InputError("--frames", "", "must be between 1 and 1000");
  if (!IsSafeFileName(options.user)) throw InputError("--user", "", std::string(kSafeFileNameRule));
  const auto users = LoadUsers(options.profile);
  if (users.size() != 1) throw InputError(options.profile.string(), "", "must be one user profile file");
  const UserProfile& person = users.begin()->second;
  if (person.user_id != options.user) {
    throw InputError(options.profile.string(), "user_id", "is '" + person.user_id + "', not the --user '" + options.user + "'");
  }
  auto identifier = identity::MakeIdentifier(options.identity, options.setup);
  auto store = memory::Store::Open(options.db);
  // consent is opt-in: a new person consents to nothing they have not stated, and an answer the
  // profile does not state leaves the one recorded before (a withdrawal is never undone unasked);
  // withdrawing biometric consent deletes their templates
  const bool is_new = store.EnsureUser(options.user, person.display_name);
  const memory::User before = store.GetUser(options.user);
  const bool history = person.consent_history.value_or(is_new ? false : before.consent_history);
  const bool biometric = person.consent_biometric.value_or(is_new ? false : before.consent_biometric);
  store.SetConsent(options.user, history, biometric);
  EnrollResult r;
  r.user = options.user;
  r.model = identifier->model_id();
  r.consent_biometric = biometric;
  r.consent_stated = person.consent_biometric.has_value();
  r.frames = options.frames;
  if (biometric) {
    FaceStage stage;
    const auto embeddings = EnrollmentEmbeddings(*stage.world, *stage.renderer, *identifier, person.face, options.frames, options.seed);
    r.faces_found = int(embeddings.size());
    for (const auto& e : embeddings) r.templates_stored += store.AddTemplate(options.user, e, r.model).has_value();
  }
  r.templates_total = int(store.Templates(options.user).size());
  return r;
}

}  // namespace hitf::harness
