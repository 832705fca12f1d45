#include "harness/internal/sensing.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "harness/faces.h"

namespace hitf::harness::internal {

Sensing::Sensing(EpisodeState& state) : s_(state) {
  perception_ = perception::MakePerception(s_.options.perception, PerceptionSetupOf());
  depth_noise_.emplace(sim::DepthNoiseOptions{.enabled = s_.options.depth_noise}, SubSeed(s_.world_seed, "harness.depth_noise"));
}

// what perception is built with: the desk, the model folder, and for the oracle alone the ground
// truth of each frame (the clean render's labels and depth)
perception::PerceptionSetup Sensing::PerceptionSetupOf() {
  perception::PerceptionSetup setup;
  setup.desk = s_.world->manifest().desk;
  setup.models_dir = s_.options.perception_models;
  setup.onnx = s_.options.onnx_files;
  if (perception::PerceptionNeedsGroundTruth(s_.options.perception)) {
    setup.truth = OracleTruthOf(*s_.world, [this] { return perception::TruthFrame{last_frame_.labels, last_clean_depth_}; });
  }
  return setup;
}

void Sensing::StartIdentity() {
  const std::string backend = s_.HasStore() ? s_.options.identity : "oracle";
  if (!(s_.options.face_rate_hz > 0 && s_.options.face_rate_hz <= 1000)) throw InputError("face_rate_hz", "", "must lie in (0, 1000]");
  identity::IdentitySetup setup = s_.options.identity_setup;
  const bool oracle = identity::IdentityNeedsGroundTruth(backend);
  if (oracle) {  // ground truth reaches the oracle alone
    setup.truth = [this]() -> std::optional<std::string> {
      if (!s_.seated || !genuine_.count(*s_.seated)) return std::nullopt;  // unknown: a stranger, or without consent
      return s_.seated;
    };
  }
  // the people enrolled: the script's list, or everyone it seats
  std::set<std::string> people(s_.script.enrolled.begin(), s_.script.enrolled.end());
  if (people.empty()) {
    for (const auto& st : s_.script.steps) {
      if (st.kind == StepKind::kArrive || st.kind == StepKind::kSwap) people.insert(st.user);
    }
  }
  for (const auto& id : people) {
    if (s_.users.at(id).SimulatedConsentBiometric(s_.options.participants_consent)) genuine_.insert(id);
  }
  identity_ = identity::MakeIdentifier(backend, setup);
  identity_sees_faces_ = !oracle;
  face_rng_.seed(SubSeed(s_.base_seed, "harness.faces"));
  if (!s_.store) return;
  // people enroll once, in good light: the scene's bright preset where it has one
  const sim::LightingPreset lighting = s_.world->lighting();
  if (s_.world->manifest().lighting_presets.count("bright")) s_.world->SetLighting("bright");
  identity::Gallery gallery;
  for (const auto& id : people) Enroll(id, gallery);
  s_.world->SetLighting(lighting);
  identity_->SetGallery(std::move(gallery));
}

// one person into β (consent recorded; templates only with biometric consent) and the gallery
void Sensing::Enroll(const std::string& id, identity::Gallery& gallery) {
  const UserProfile& u = s_.users.at(id);
  s_.store->EnsureUser(id, u.display_name);
  const bool recruited = s_.options.participants_consent;
  s_.store->SetConsent(id, u.SimulatedConsentHistory(recruited), u.SimulatedConsentBiometric(recruited));
  if (!identity_sees_faces_ || !u.SimulatedConsentBiometric(recruited)) return;
  for (const auto& e : EnrollmentEmbeddings(*s_.world, *s_.renderer, *identity_, u.face, s_.options.enroll_frames,
                                            SubSeed(s_.base_seed, "enroll." + id))) {
    s_.store->AddTemplate(id, e, identity_->model_id());
  }
  for (const auto& t : s_.store->Templates(id)) {
    if (t.model == identity_->model_id()) gallery[id].push_back(t.embedding);
  }
}

std::optional<std::string> Sensing::Believed() {
  if (!identity_sees_faces_) identity_->Observe({});  // the oracle answers at once
  return identity_->active_user();
}

std::optional<std::string> Sensing::BelievedNow() const { return identity_ ? identity_->active_user() : std::nullopt; }

// one face-camera frame at the face rate: the seated person (or the empty seat) under this frame's
// conditions, into the identifier's vote
void Sensing::WatchFace() {
  if (!identity_sees_faces_) return;
  s_.world->SetFaceConditions(sim::SampleFaceConditions(face_rng_));
  const identity::FaceFrame frame = [&] {
    auto timed = s_.result.stages.Time("face_render");
    return FaceFrameOf(*s_.world, *s_.renderer);
  }();
  auto timed = s_.result.stages.Time("identity");
  identity_->Observe(frame);
  ++s_.result.face_frames;
  CountWindow();
}

// the vote against who sits, once they have sat a full window
void Sensing::CountWindow() {
  if (s_.seated != watched_seat_) {
    watched_seat_ = s_.seated;
    frames_on_seat_ = 0;
  }
  if (!s_.seated || ++frames_on_seat_ < s_.options.identity_setup.vote.window) return;
  const auto& active = identity_->active_user();
  IdentityWindows& w = s_.result.identity_windows;
  if (genuine_.count(*s_.seated)) {
    ++w.genuine;
    if (active != s_.seated) ++w.false_rejects, w.misidentified += active.has_value();
  } else {
    ++w.impostor;
    w.false_accepts += active.has_value();
  }
}

// steps physics, with a face frame every 1 / face_rate_hz of simulated time and the beat's callback
// (the video's frame: on the same beat, so that a video never changes how physics is stepped; idle
// skipping goes by these chunks)
void Sensing::StepWatchingFaces(int steps) {
  sim::World& world = *s_.world;
  const int steps_per_face = std::max(1, int(std::lround(1.0 / (s_.options.face_rate_hz * world.timestep_s()))));
  while (steps > 0) {
    if (face_countdown_ <= 0) face_countdown_ = steps_per_face;
    const int k = std::min(steps, face_countdown_);
    {
      auto timed = s_.result.stages.Time("physics");
      if (s_.options.skip_idle_physics) world.StepUnlessAtRest(k);
      else world.Step(k);
    }
    steps -= k;
    face_countdown_ -= k;
    if (face_countdown_ == 0) {
      WatchFace();
      if (on_face_beat_) on_face_beat_();
    }
  }
}

void Sensing::Wait(double seconds) {
  const double dt = s_.world->timestep_s();
  const int steps_per_look = std::max(1, int(std::lround(s_.options.observe_period_s / dt)));
  const int total = std::max(1, int(std::lround(seconds / dt)));
  for (int done = 0; done < total; done += steps_per_look) {
    StepWatchingFaces(std::min(steps_per_look, total - done));
    Look();
  }
}

// the desk camera: RGB, depth with the camera's errors, and (for the noise model and the oracle)
// the segmentation
perception::RgbdFrame Sensing::DeskFrame() {
  {
    auto timed = s_.result.stages.Time("desk_render");
    last_frame_ = s_.renderer->Render(*s_.world, "desk_rgbd", {true, true, true});
  }
  if (last_frame_.depth_m.empty()) throw std::runtime_error("perception needs a GL renderer (RGB-D frames); got none");
  auto timed = s_.result.stages.Time("depth_noise");
  last_clean_depth_ = last_frame_.depth_m.clone();
  depth_noise_->Apply(*s_.world, last_frame_);
  geometry::CameraModel camera = last_frame_.camera;
  if (s_.desk_camera_pose) camera.T_world_cam = *s_.desk_camera_pose;  // where the robot believes the camera is
  return {camera, last_frame_.sim_time_s, last_frame_.rgb, last_frame_.depth_m};
}

// a fresh observation, or the last one while the desk has rested since it was taken
perception::Observation Sensing::LookAtDesk() {
  if (s_.options.reuse_resting_looks && last_look_ && looked_at_rest_ && s_.world->revision() == look_revision_) {
    perception::Observation obs = *last_look_;
    ++s_.result.reused_looks;
    obs.sim_time_s = s_.world->time_s();
    obs.elapsed_ms = 0;
    return obs;
  }
  const perception::RgbdFrame frame = DeskFrame();
  last_look_ = [&] {
    auto timed = s_.result.stages.Time("perception");
    return perception_->Observe(frame);
  }();
  looked_at_rest_ = s_.world->AtRest();
  look_revision_ = s_.world->revision();
  return *last_look_;
}

std::optional<std::string> ObjectAt(const sim::World& world, const Eigen::Vector2d& xy) {
  std::optional<std::string> best;
  double best_dist = 1e9;
  for (const auto& [name, footprint] : world.FootprintsOnDesk()) {
    if (!footprint.Contains(xy, 0.01)) continue;
    const double dist = (footprint.center_xy_m - xy).norm();
    if (dist < best_dist) best = name, best_dist = dist;
  }
  return best;
}

perception::Observation Sensing::Look() {
  auto obs = LookAtDesk();
  truth_of_label_.clear();
  for (const auto& d : obs.detections) {
    if (auto name = ObjectAt(*s_.world, d.position_world_m.head<2>())) truth_of_label_[d.label] = ever_truth_of_label_[d.label] = *name;
  }
  const int committed = s_.pipeline->snapshots_committed();
  const auto believed = Believed();
  auto timed = s_.result.stages.Time("scene_events");
  LogEvents(s_.pipeline->Observe(obs, believed));
  if (StrangerSeated()) s_.result.stranger_writes += s_.pipeline->snapshots_committed() - committed;
  return obs;
}

// the scene events as event lines: each label with the object it is (when perception's label is
// not the object's name)
void Sensing::LogEvents(const std::vector<pipeline::SceneEvent>& events) {
  for (const auto& e : events) {
    std::string line = EpisodeState::Clock(e.sim_time_s) + " " + std::string(pipeline::SceneEventKindName(e.kind));
    if (e.kind != pipeline::SceneEventKind::kChanged) {
      for (const auto& o : e.objects) {
        const auto truth = truth_of_label_.find(o);
        line += " " + o;
        if (truth == truth_of_label_.end()) line += " [phantom]";
        else if (truth->second != o) line += " [" + truth->second + "]";
        line += ",";
      }
      if (line.back() == ',') line.pop_back();
    } else {
      line += " (" + std::to_string(e.objects.size()) + " objects)";
    }
    s_.result.events.push_back(line);
  }
}

}  // namespace hitf::harness::internal
