// Runs one scripted episode: the simulated users act in simulated time, the system observes at a
// fixed period, and at each tidy trigger it decides and executes while the seated user rates.
#include <cstdio>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <set>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "harness/harness.h"
#include "identity/identity.h"
#include "perception/perception.h"
#include "pipeline/pipeline.h"
#include "planning/planning.h"

namespace hitf::harness {
namespace {

constexpr double kSettleAfterHumanS = 4.0;  // after a user's burst of moves: past the 3 s stillness window
constexpr double kAddedObjectLookS = 1.0;

std::string Letter(char c) { return c ? std::string(1, c) : std::string(); }
std::string Clock(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", t);
  return buf;
}

// everything one run holds
class EpisodeRun {
 public:
  EpisodeRun(const EpisodeScript& script, const std::map<std::string, UserProfile>& users, const RunOptions& options,
             reasoning::Reasoner& reasoner, const sim::ObjectLibrary& library, std::unique_ptr<sim::Renderer>* renderer_between_runs)
      : script_(script), users_(users), options_(options), reasoner_(reasoner), library_(library), renderer_between_runs_(renderer_between_runs),
        base_seed_(script.seed ^ (options.seed * 0x9E3779B97F4A7C15ull)), rng_(SubSeed(base_seed_, "harness.users")) {
    if (options_.baselines) {
      // the ceiling reads the seated user's hidden rules for the object being decided (set in Tidy)
      oracle_ = reasoning::MakeOracleReasoner([this](const reasoning::PlacementQuery&) { return truth_; });
      majority_ = reasoning::MakeMajorityReasoner();
    }
  }

  EpisodeResult Run() {
    const auto wall_start = std::chrono::steady_clock::now();
    const auto manifest = sim::SceneManifest::Resolve(script_.scene);
    sim::WorldOptions wo;
    wo.seed = SubSeed(script_.seed ^ (options_.seed * 0x9E3779B97F4A7C15ull), "harness.world");
    // objects that appear later wait off the desk (every config builds the same world, earlier
    // sessions' objects included)
    for (const auto& name : script_.AllObjects()) {
      const bool later = std::find(script_.objects.begin(), script_.objects.end(), name) == script_.objects.end();
      wo.objects.push_back({name, std::nullopt, std::nullopt, later});
    }
    wo.lighting = options_.lighting.value_or(script_.lighting);
    wo.user_present = false;
    world_.emplace(sim::World::Build(manifest, library_, wo));
    renderer_ = renderer_between_runs_ && *renderer_between_runs_
                    ? sim::Renderer::Rebind(std::move(*renderer_between_runs_), *world_)
                    : sim::Renderer::Create(*world_, sim::GlBackendFromEnvironment());
    result_.renderer = renderer_->description();
    perception_ = perception::MakePerception(options_.perception, PerceptionSetup());
    depth_noise_.emplace(sim::DepthNoiseOptions{.enabled = options_.depth_noise}, SubSeed(wo.seed, "harness.depth_noise"));
    planning::ExecutorConfig ec;
    ec.seed = SubSeed(base_seed_, "harness.planner");
    executor_ = planning::MakeExecutor(options_.executor, ec);
    if (options_.executor != "kinematic") {
      // the arm acts on what perception sees through the desk camera's calibrated pose
      if (options_.calibrated_desk_camera) {
        desk_camera_pose_ = *options_.calibrated_desk_camera;
      } else {
        const auto calibration = CalibrateDeskCamera(manifest, library_, SubSeed(base_seed_, "harness.calibration"));
        desk_camera_pose_ = calibration.world_T_camera;
        result_.calibration = calibration.ToJson();
      }
    }
    if (HasStore()) {
      std::filesystem::create_directories(options_.store_dir);
      const auto path = SafeChildPath(options_.store_dir, script_.name + "_seed" + std::to_string(options_.seed) +
                                                              (options_.lighting ? "_" + *options_.lighting : "") + ".db",
                                      "episode '" + script_.name + "' store");
      for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path.string() + suffix);
      store_.emplace(memory::Store::Open(path));
    }
    StartVideo();
    StartIdentity();
    pipeline::PipelineOptions po;
    po.config = options_.config;
    po.scope = options_.new_only ? pipeline::DecideScope::kNewOnly : pipeline::DecideScope::kAll;
    po.commit_policy = options_.commit_policy;
    po.episode = script_.name;
    pipeline_.emplace(po, reasoner_, store_ ? &*store_ : nullptr, world_->manifest().desk);

    for (size_t i = 0; i < script_.steps.size(); ++i) {
      // earlier sessions matter only to β; without one (S1, S2) they change nothing the run sees
      // (each visit draws from its own stream), so they are skipped
      if (script_.steps[i].earlier_session && !HasStore()) continue;
      overlay_step_ = "step " + std::to_string(i + 1) + "/" + std::to_string(script_.steps.size()) + ": " + script_.steps[i].kind +
                      (script_.steps[i].earlier_session ? " (earlier session)" : "");
      DoStep(int(i), script_.steps[i]);
    }
    if (video_) VideoFrame();
    video_.reset();  // the file is complete before the run returns
    result_.sim_time_s = world_->time_s();
    result_.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    result_.snapshots_committed = pipeline_->snapshots_committed();
    if (renderer_between_runs_) *renderer_between_runs_ = std::move(renderer_);
    return std::move(result_);
  }

 private:
  bool HasStore() const { return options_.config == reasoning::AblationConfig::kS3; }

  std::optional<std::string> Believed() {
    if (!identity_sees_faces_) identity_->Observe({});  // the oracle answers at once
    return identity_->active_user();
  }

  // the identifier of this run: the configured backend where β is (S3), the oracle elsewhere (S1
  // and S2 keep no per-user history, so who sits changes nothing they decide); then enrollment of
  // everyone the script seats, as far as they consent
  void StartIdentity() {
    const std::string backend = HasStore() ? options_.identity : "oracle";
    if (!(options_.face_rate_hz > 0 && options_.face_rate_hz <= 1000)) throw InputError("face_rate_hz", "", "must lie in (0, 1000]");
    identity::IdentitySetup setup = options_.identity_setup;
    if (backend == "oracle") {  // ground truth reaches the oracle alone
      setup.truth = [this]() -> std::optional<std::string> {
        if (!seated_ || !users_.at(*seated_).consent_biometric) return std::nullopt;  // unknown without consent
        return seated_;
      };
    }
    identity_ = identity::MakeIdentifier(backend, setup);
    identity_sees_faces_ = backend != "oracle";
    face_rng_.seed(SubSeed(base_seed_, "harness.faces"));
    if (!store_) return;
    std::set<std::string> people;
    for (const auto& st : script_.steps) {
      if (st.kind == "arrive" || st.kind == "swap") people.insert(st.user);
    }
    // people enroll once, in good light: the scene's bright preset where it has one
    const sim::LightingPreset lighting = world_->lighting();
    if (world_->manifest().lighting_presets.count("bright")) world_->SetLighting("bright");
    identity::Gallery gallery;
    for (const auto& id : people) {
      const UserProfile& u = users_.at(id);
      store_->EnsureUser(id, u.display_name);
      store_->SetConsent(id, u.consent_history, u.consent_biometric);
      if (!identity_sees_faces_ || !u.consent_biometric) continue;
      for (const auto& e : EnrollmentEmbeddings(*world_, *renderer_, *identity_, u.face, options_.enroll_frames, SubSeed(base_seed_, "enroll." + id))) {
        store_->AddTemplate(id, e, identity_->model_id());
      }
      for (const auto& t : store_->Templates(id)) {
        if (t.model == identity_->model_id()) gallery[id].push_back(t.embedding);
      }
    }
    world_->SetLighting(lighting);
    identity_->SetGallery(std::move(gallery));
  }

  // the overview camera as an MP4 (RunOptions::video_dir), one frame per face-camera period of
  // simulated time (0.2 s), during the arm's motions too, played at twice real time
  void StartVideo() {
    if (options_.video_dir.empty()) return;
    std::filesystem::create_directories(options_.video_dir);
    const auto path = SafeChildPath(options_.video_dir,
                                    script_.name + "_seed" + std::to_string(options_.seed) + (options_.lighting ? "_" + *options_.lighting : "") + ".mp4",
                                    "episode '" + script_.name + "' video");
    video_.emplace(path, *renderer_, *world_, "overview", 2 * options_.face_rate_hz);
    executor_->SetObserver([this](const sim::World&) { VideoFrame(); }, 1.0 / options_.face_rate_hz);
  }

  // one video frame with the overlay: config, episode and time; who sits and who the system
  // believes sits; the step; the latest decision and its rating
  void VideoFrame() {
    char clock[32];
    std::snprintf(clock, sizeof clock, "t = %.1f s", world_->time_s());
    const std::string config = options_.config_label.empty() ? std::string(reasoning::AblationConfigName(options_.config)) : options_.config_label;
    std::string who = "seated: " + seated_.value_or("nobody");
    if (identity_) who += "   believed: " + identity_->active_user().value_or("nobody");
    video_->Frame(*world_, {config + "   " + script_.name + " (seed " + std::to_string(options_.seed) + ")   " + clock, who, overlay_step_,
                            overlay_decision_.empty() ? "no decision yet" : overlay_decision_, overlay_rating_});
  }

  // the video overlay's decision lines: the object, the region decided, what the arm did (so far)
  // and the user's rating of the decision
  void ShowDecision(const std::string& object, const DecisionRow& row, const UserProfile& rater) {
    if (!video_) return;
    overlay_decision_ = "decided: " + object + " -> " + (row.decided_region.empty() ? "nothing" : "region " + row.decided_region) + " (" +
                        (row.status.empty() ? "placing" : row.status) + ")";
    overlay_rating_ = "rated " + std::to_string(row.likert) + "/5: " + rater.user_id + " wants it in " + row.preferred_region;
  }

  // one face-camera frame at the face rate: the seated person (or the empty seat) under this
  // frame's conditions, into the identifier's vote
  void WatchFace() {
    if (!identity_sees_faces_) return;
    world_->SetFaceConditions(sim::SampleFaceConditions(face_rng_));
    identity_->Observe(FaceFrameOf(*world_, *renderer_));
    ++result_.face_frames;
  }

  // steps physics, with a face frame every 1 / face_rate_hz of simulated time, and a video frame
  // then when recording (on the same beat, so that a video never changes how physics is stepped:
  // idle skipping goes by these chunks)
  void StepWatchingFaces(int steps) {
    const int steps_per_face = std::max(1, int(std::lround(1.0 / (options_.face_rate_hz * world_->timestep_s()))));
    while (steps > 0) {
      if (face_countdown_ <= 0) face_countdown_ = steps_per_face;
      const int k = std::min(steps, face_countdown_);
      if (options_.skip_idle_physics) world_->StepUnlessAtRest(k);
      else world_->Step(k);
      steps -= k;
      face_countdown_ -= k;
      if (face_countdown_ == 0) {
        WatchFace();
        if (video_) VideoFrame();
      }
    }
  }

  // what perception is built with: the desk, the model folder, and for the oracle alone the
  // ground truth of each frame (the clean render's labels and depth)
  perception::PerceptionSetup PerceptionSetup() {
    perception::PerceptionSetup setup;
    setup.desk = world_->manifest().desk;
    setup.models_dir = options_.perception_models;
    setup.onnx = options_.onnx_files;
    if (options_.perception == "oracle") {
      setup.truth = OracleTruthOf(*world_, [this] { return perception::TruthFrame{last_frame_.labels, last_clean_depth_}; });
    }
    return setup;
  }

  // the desk camera: RGB, depth with the camera's errors, and (for the noise model and the oracle)
  // the segmentation
  perception::RgbdFrame DeskFrame() {
    last_frame_ = renderer_->Render(*world_, "desk_rgbd", {true, true, true});
    if (last_frame_.depth_m.empty()) throw std::runtime_error("perception needs a GL renderer (RGB-D frames); got none");
    last_clean_depth_ = last_frame_.depth_m.clone();
    depth_noise_->Apply(*world_, last_frame_);
    geometry::CameraModel camera = last_frame_.camera;
    if (desk_camera_pose_) camera.T_world_cam = *desk_camera_pose_;  // where the robot believes the camera is
    return {camera, last_frame_.sim_time_s, last_frame_.rgb, last_frame_.depth_m};
  }

  // a fresh observation, or the last one while the desk has rested since it was taken
  perception::Observation LookAtDesk() {
    if (options_.reuse_resting_looks && last_look_ && looked_at_rest_ && world_->revision() == look_revision_) {
      perception::Observation obs = *last_look_;
      ++result_.reused_looks;
      obs.sim_time_s = world_->time_s();
      obs.elapsed_ms = 0;
      return obs;
    }
    last_look_ = perception_->Observe(DeskFrame());
    looked_at_rest_ = world_->AtRest();
    look_revision_ = world_->revision();
    return *last_look_;
  }

  // which object on the desk a detection is: the one whose true footprint holds its position
  // (the nearest centre when several do); none for a phantom
  std::optional<std::string> TruthOf(const perception::Detection& d) const {
    std::optional<std::string> best;
    double best_dist = 1e9;
    for (const auto& [name, footprint] : world_->FootprintsOnDesk()) {
      if (!footprint.Contains(d.position_world_m.head<2>(), 0.01)) continue;
      const double dist = (footprint.center_xy_m - d.position_world_m.head<2>()).norm();
      if (dist < best_dist) best = name, best_dist = dist;
    }
    return best;
  }

  perception::Observation Look() {
    auto obs = LookAtDesk();
    truth_of_label_.clear();
    for (const auto& d : obs.detections) {
      if (auto name = TruthOf(d)) truth_of_label_[d.label] = ever_truth_of_label_[d.label] = *name;
    }
    for (const auto& e : pipeline_->Observe(obs, Believed())) {
      std::string line = Clock(e.sim_time_s) + " " + std::string(pipeline::SceneEventKindName(e.kind));
      if (e.kind != pipeline::SceneEventKind::kChanged) {
        // each label with the object it is (when perception's label is not the object's name)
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
      result_.events.push_back(line);
    }
    return obs;
  }

  // advances simulated time, looking at the desk every observe period
  void Wait(double seconds) {
    const int steps_per_look = std::max(1, int(std::lround(options_.observe_period_s / world_->timestep_s())));
    const int total = std::max(1, int(std::lround(seconds / world_->timestep_s())));
    for (int done = 0; done < total; done += steps_per_look) {
      StepWatchingFaces(std::min(steps_per_look, total - done));
      Look();
    }
  }

  using Obstacles = std::vector<std::pair<std::string, sim::Footprint>>;

  // is there room for `name` with its origin at `xy` and yaw `yaw` among `others` (1 cm apart)?
  bool FreeAt(const std::string& name, const Eigen::Vector2d& xy, double yaw, const Obstacles& others) const {
    const sim::Footprint mine = library_.Get(name).FootprintAt(xy, yaw);
    if (!world_->manifest().desk.Contains(mine, 0.01)) return false;
    for (const auto& [_, theirs] : others) {
      if (mine.Overlaps(theirs, 0.01)) return false;
    }
    return true;
  }

  struct Spot {
    Eigen::Vector2d xy;
    double yaw;
  };

  // where a user puts an object inside a region: near its middle with the user's jitter, roughly
  // square to the desk
  std::optional<Spot> SpotInRegion(const std::string& name, char region, double jitter) {
    const auto* cell = world_->manifest().desk.Region(region);
    std::normal_distribution<double> n(0, std::max(jitter, 1e-4)), turn(0, 8 * M_PI / 180);
    std::uniform_real_distribution<double> ux(cell->min_xy_m.x(), cell->max_xy_m.x()), uy(cell->min_xy_m.y(), cell->max_xy_m.y());
    const Obstacles others = world_->FootprintsOnDesk(name);
    for (int attempt = 0; attempt < 300; ++attempt) {
      // first near the middle, then anywhere in the cell
      const Eigen::Vector2d p = attempt < 40 ? Eigen::Vector2d(cell->center_xy_m + Eigen::Vector2d(n(rng_), n(rng_)))
                                             : Eigen::Vector2d(ux(rng_), uy(rng_));
      const double yaw = (attempt % 2) * M_PI / 2 + turn(rng_);
      // the footprint's centre (where the object counts as being) goes inside the cell
      const Eigen::Vector2d c = library_.Get(name).FootprintAt(p, yaw).center_xy_m;
      if (c.x() < cell->min_xy_m.x() || c.x() > cell->max_xy_m.x() || c.y() < cell->min_xy_m.y() || c.y() > cell->max_xy_m.y()) continue;
      if (FreeAt(name, p, yaw, others)) return Spot{p, yaw};
    }
    return std::nullopt;
  }

  std::optional<Spot> SpotAnywhere(const std::string& name) {
    const auto& desk = world_->manifest().desk;
    std::uniform_real_distribution<double> ux(desk.center_xy_m.x() - desk.size_xy_m.x() / 2, desk.center_xy_m.x() + desk.size_xy_m.x() / 2);
    std::uniform_real_distribution<double> uy(desk.center_xy_m.y() - desk.size_xy_m.y() / 2, desk.center_xy_m.y() + desk.size_xy_m.y() / 2);
    const Obstacles others = world_->FootprintsOnDesk(name);
    for (int attempt = 0; attempt < 400; ++attempt) {
      const Eigen::Vector2d p(ux(rng_), uy(rng_));
      const double yaw = Yaw();
      if (FreeAt(name, p, yaw, others)) return Spot{p, yaw};
    }
    return std::nullopt;
  }

  double Yaw() { return std::uniform_real_distribution<double>(-M_PI, M_PI)(rng_); }

  std::vector<std::string> OnDesk() const {
    std::vector<std::string> out;
    for (const auto& s : world_->ObjectStates()) {
      if (s.on_desk) out.push_back(s.name);
    }
    return out;
  }

  // a user puts `name` in its preferred region; false when there is no room
  bool PutInPlace(const UserProfile& u, const std::string& name) {
    const char want = u.PreferredRegion(library_.Get(name));
    if (auto spot = SpotInRegion(name, want, u.arrange_jitter_m)) {
      world_->SetObjectPose(name, spot->xy, spot->yaw);
      Wait(options_.human_move_s);
      return true;
    }
    result_.events.push_back(Clock(world_->time_s()) + " " + u.user_id + " finds no room for " + name + " in " + std::string(1, want));
    return false;
  }

  void DoStep(int index, const EpisodeStep& step) {
    if (step.kind == "arrive") {
      const UserProfile& u = users_.at(step.user);
      // each visit draws from its own stream, so what a user does does not depend on earlier steps' draws
      rng_.seed(SubSeed(base_seed_, "harness.users.step" + std::to_string(index)));
      seated_ = u.user_id;
      added_this_task_.clear();
      world_->SetFaceAppearance(u.face);
      world_->SetUserPresent(true);
      pipeline_->StartTask(world_->time_s());
      Wait(1.0);
    } else if (step.kind == "swap") {
      // another person takes the seat: no new task, nothing tells the pipeline but identity
      const UserProfile& u = users_.at(step.user);
      rng_.seed(SubSeed(base_seed_, "harness.users.step" + std::to_string(index)));
      result_.events.push_back(Clock(world_->time_s()) + " " + seated_.value_or("?") + " gives the seat to " + u.user_id);
      seated_ = u.user_id;
      world_->SetFaceAppearance(u.face);
      Wait(1.0);
    } else if (step.kind == "leave") {
      seated_.reset();
      world_->SetUserPresent(false);
      Wait(1.0);
    } else if (step.kind == "arrange") {
      const UserProfile& u = users_.at(*seated_);
      for (const auto& name : OnDesk()) {
        const auto s = world_->ObjectStateOf(name);
        if (s.region && *s.region == u.PreferredRegion(library_.Get(name)) && s.upright) continue;
        PutInPlace(u, name);
      }
      // objects the user brings along go straight to their places (no room: they stay away)
      for (const auto& name : step.objects) PutInPlace(u, name);
      Wait(kSettleAfterHumanS);
    } else if (step.kind == "correct") {
      // the user moves what they rate 2 or less (where it rests) to where they want it
      const UserProfile& u = users_.at(*seated_);
      int moved = 0;
      for (const auto& name : OnDesk()) {
        if (Rate(u, library_.Get(name), world_->ObjectStateOf(name), true).likert > 2) continue;
        moved += PutInPlace(u, name);
      }
      if (moved) result_.events.push_back(Clock(world_->time_s()) + " " + u.user_id + " corrects " + std::to_string(moved) + " object(s)");
      Wait(kSettleAfterHumanS);
    } else if (step.kind == "clear") {
      for (const auto& name : OnDesk()) world_->ParkObject(name);
      Wait(kAddedObjectLookS);
    } else if (step.kind == "scatter") {
      auto names = OnDesk();
      std::shuffle(names.begin(), names.end(), rng_);
      const size_t k = size_t(std::lround(step.fraction * double(names.size())));
      for (size_t i = 0; i < k && i < names.size(); ++i) {
        if (auto spot = SpotAnywhere(names[i])) world_->SetObjectPose(names[i], spot->xy, spot->yaw);
        Wait(0.5);
      }
      Wait(kSettleAfterHumanS);
    } else if (step.kind == "add") {
      added_this_task_.insert(step.object);
      if (auto spot = SpotAnywhere(step.object)) world_->SetObjectPose(step.object, spot->xy, spot->yaw);
      Wait(kAddedObjectLookS);
    } else if (step.kind == "remove") {
      world_->ParkObject(step.object);
      Wait(kAddedObjectLookS);
    } else if (step.kind == "lighting") {
      // a run under a fixed lighting (--lighting) keeps it: the script's own switches are skipped
      if (!options_.lighting) world_->SetLighting(step.preset);
      Wait(0.5);
    } else if (step.kind == "wait") {
      Wait(step.seconds);
    } else if (step.kind == "tidy") {
      Tidy(index);
    }
  }

  // the overview camera as a PNG (for looking at what a tidy did)
  void Picture(int index, const char* when) {
    if (options_.pictures_dir.empty()) return;
    std::filesystem::create_directories(options_.pictures_dir);
    const sim::Frame f = renderer_->Render(*world_, "overview", {true, false, false});
    if (f.rgb.empty()) return;
    cv::Mat bgr;
    cv::cvtColor(f.rgb, bgr, cv::COLOR_RGB2BGR);
    const auto path = SafeChildPath(options_.pictures_dir,
                                    script_.name + "_seed" + std::to_string(options_.seed) + "_step" + std::to_string(index) + "_" + when + ".png",
                                    "episode '" + script_.name + "' picture");
    if (!cv::imwrite(path.string(), bgr)) throw std::runtime_error("cannot write " + path.string());
  }

  void Tidy(int index) {
    const UserProfile& rater = users_.at(*seated_);
    Picture(index, "before");
    const auto first = Look();
    // the objects this tidy should decide, by ground truth: every object on the desk, or (new
    // objects only) those added in this task; one perception misses gets a row rated 1
    std::set<std::string> expected;
    for (const auto& name : OnDesk()) {
      if (!options_.new_only || added_this_task_.count(name)) expected.insert(name);
    }
    for (const auto& label : pipeline_->TidySet(first)) {
      const auto obs = Look();
      const auto believed = Believed();
      const auto d = pipeline_->Decide(label, obs, believed);
      const auto truth = truth_of_label_.find(label);
      if (truth == truth_of_label_.end()) {
        // the desk holds nothing where perception saw this: nothing to move and nothing to rate
        ++result_.phantom_decisions;
        result_.events.push_back(Clock(world_->time_s()) + " phantom " + label);
        continue;
      }
      const std::string object = truth->second;
      if (!expected.erase(object)) {
        // a second detection of an object already decided in this tidy, or (new objects only) an
        // object perception took for new that is not: not executed, not rated, counted
        ++result_.extra_decisions;
        continue;
      }
      DecisionRow row = RowAt(index, rater, object);
      row.perceived = label;
      row.believed_user = believed.value_or("");
      row.source = d.source;
      row.is_new = d.is_new;
      row.already_in_place = d.already_in_place;
      row.decided_region = Letter(d.decided_region);
      row.failure = d.failure;
      if (d.reasoning) {
        row.backend = d.reasoning->backend;
        row.next_to = d.reasoning->next_to;
        row.fallback = d.reasoning->fallback;
        row.fallback_reason = d.reasoning->fallback_reason;
        row.analysis = d.reasoning->analysis;
        row.rationale = d.reasoning->rationale;
      } else {
        row.backend = "history";
      }
      row.perception_ms = d.perception_ms;
      row.memory_ms = d.memory_ms;
      row.reasoning_ms = d.reasoning_ms;
      row.latency_ms = d.latency_ms();
      const sim::ObjectInfo& info = library_.Get(object);
      row.user_split = rater.split;
      // the decision is rated on the region it names; the execution below on where the object rests
      row.preferred_region = Letter(rater.PreferredRegion(info));
      RateDecision(d.decided_region, row);
      if (d.query) row.stratum = Inferable(object, obs, believed, rater) ? "inferable" : "not_inferable";
      ShowDecision(object, row, rater);  // while the arm acts on it
      bool placed = false;
      if (d.target.found) {
        row.target_region = Letter(d.target.region);
        row.target_x_m = d.target.xy_m.x();
        row.target_y_m = d.target.xy_m.y();
      }
      if (d.already_in_place) {
        placed = true;
        row.status = "already_in_place";
      } else if (d.target.found) {
        const auto outcome = executor_->Place(*world_, Request(label, object, d.target, obs));
        // a missed target, a fall, a drop or a push still put the object somewhere: the rater
        // judges where it is; after a refusal or a failed grasp it was not placed
        using planning::ExecutionStatus;
        placed = outcome.ok() || outcome.status == ExecutionStatus::kMissedTarget || outcome.status == ExecutionStatus::kFellOver ||
                 outcome.status == ExecutionStatus::kDropped || outcome.status == ExecutionStatus::kCollision;
        row.status = std::string(planning::ExecutionStatusName(outcome.status));
        if (!outcome.ok()) row.failure = outcome.detail;
        row.grasp = outcome.grasp;
        row.plan_ms = 1000 * outcome.plan_time_s;
        row.execution_sim_s = outcome.sim_time_s;
        row.execution_wall_s = outcome.wall_s;
        pipeline_->RecordExecution(believed, label, d.target.region, row.status, row.latency_ms / 1000, world_->time_s());
      } else {
        row.status = "no_target";
      }
      const auto rest = world_->ObjectStateOf(object);
      const Rating rating = Rate(rater, info, rest, placed);
      row.rest_x_m = rest.position_world_m.x();
      row.rest_y_m = rest.position_world_m.y();
      row.rest_region = Letter(rating.rest);
      row.execution_likert = rating.likert;
      row.execution_distance = rating.distance;
      // the baselines at the same point, on the same query (rated, never executed)
      if (d.query && oracle_) AskBaselines(*d.query, row, index);
      ShowDecision(object, row, rater);
      result_.decisions.push_back(std::move(row));
    }
    for (const auto& object : expected) result_.decisions.push_back(MissedRow(index, rater, object));
    pipeline_->FinishTrigger(world_->time_s());
    Picture(index, "after");
    Wait(options_.after_tidy_s);
  }

  // what the executor is asked: the target, and the desk as perceived in `obs` (the decided
  // object's detection, and the others as obstacles under their perceived labels); only the
  // object's name is the world's, for the executor to act on and judge
  planning::PlaceRequest Request(const std::string& label, const std::string& object, const pipeline::Target& target,
                                 const perception::Observation& obs) const {
    planning::PlaceRequest request{object, target.xy_m, target.yaw_rad, target.half_extents_m, std::nullopt, {}};
    for (const auto& det : obs.detections) {
      planning::SeenObject seen{det.label, det.footprint, det.height_m};
      if (det.label == label) {
        seen.name = object;
        request.seen = seen;
      } else {
        request.obstacles.push_back(std::move(seen));
      }
    }
    return request;
  }

  // a row for deciding `object` at step `index`, rated by `rater`: where and when, nothing decided yet
  DecisionRow RowAt(int index, const UserProfile& rater, const std::string& object) const {
    DecisionRow row;
    row.episode = script_.name;
    row.config = options_.config_label.empty() ? std::string(reasoning::AblationConfigName(options_.config)) : options_.config_label;
    row.seed = options_.seed;
    row.step = index;
    row.session = script_.steps[size_t(index)].session;
    row.user = rater.user_id;
    row.object = object;
    row.lighting = world_->lighting().name;
    return row;
  }

  // a decision perception made impossible: an object on the desk that no detection was; rated 1
  DecisionRow MissedRow(int index, const UserProfile& rater, const std::string& object) {
    DecisionRow row = RowAt(index, rater, object);
    row.source = row.backend = "not_perceived";
    row.is_new = added_this_task_.count(object) > 0;
    row.user_split = rater.split;
    row.preferred_region = Letter(rater.PreferredRegion(library_.Get(object)));
    row.status = "not_perceived";
    row.failure = "perception did not see it";
    RateDecision(0, row);
    const auto rest = world_->ObjectStateOf(object);
    const Rating rating = Rate(rater, library_.Get(object), rest, false);
    row.rest_x_m = rest.position_world_m.x();
    row.rest_y_m = rest.position_world_m.y();
    row.rest_region = Letter(rating.rest);
    row.execution_likert = rating.likert;
    row.execution_distance = rating.distance;
    return row;
  }

  // rates the region a decision names against the row's preferred region (none named: 1)
  static void RateDecision(char region, DecisionRow& row) {
    row.distance = region ? RegionDistance(region, row.preferred_region[0]) : -1;
    row.likert = region ? LikertOfDistance(row.distance) : 1;
  }

  // the oracle, random and majority baselines on the policy's query at the policy's decision point
  // (`row`): one row each, rated and never executed. The random floor draws kRandomDraws times from
  // a stream seeded by the point alone, not by how many decisions came before.
  void AskBaselines(const reasoning::PlacementQuery& query, const DecisionRow& row, int index) {
    truth_ = row.preferred_region;
    const auto random = reasoning::MakeRandomReasoner(SubSeed(base_seed_, "baseline.random." + std::to_string(index) + "." + row.object));
    for (reasoning::Reasoner* baseline : {oracle_.get(), random.get(), majority_.get()}) {
      auto region_of = [](const reasoning::PlacementDecision& d) { return d.ok() ? d.location[0] : char(0); };
      const auto bd = baseline->Decide(query, options_.config);
      const char region = region_of(bd);
      DecisionRow br = row;  // the same decision point, with the baseline's decision and no execution
      br.policy = br.backend = std::string(baseline->name());
      br.source = "baseline";
      br.status = "not_executed";
      br.fallback = br.already_in_place = false;
      br.fallback_reason.clear();
      br.next_to = bd.next_to;
      br.analysis = bd.analysis;
      br.rationale = bd.rationale;
      br.target_region.clear();
      br.rest_region.clear();
      br.target_x_m = br.target_y_m = br.rest_x_m = br.rest_y_m = 0;
      br.execution_likert = 1;
      br.execution_distance = -1;
      br.perception_ms = br.memory_ms = 0;
      br.grasp.clear();
      br.plan_ms = br.execution_sim_s = br.execution_wall_s = 0;
      br.latency_ms = br.reasoning_ms = bd.latency_ms;
      br.decided_region = region ? std::string(1, region) : std::string();
      br.failure = bd.ok() ? std::string() : bd.error;
      RateDecision(region, br);
      br.draws_mean_likert = br.likert;
      if (baseline == random.get()) {
        // the floor's further draws at this point (the first is the row's decision)
        double sum = br.likert;
        DecisionRow draw = br;
        for (int k = 1; k < kRandomDraws; ++k) {
          RateDecision(region_of(baseline->Decide(query, options_.config)), draw);
          sum += draw.likert;
        }
        br.draws_mean_likert = sum / kRandomDraws;
      }
      result_.decisions.push_back(std::move(br));
    }
    truth_.reset();
  }

  // does the evidence this config sees (the desk's other objects; in S3 also the believed user's
  // history in β, at each object's modal region) hold an object that the rater's rules send to
  // the same region by the same rule, shown in that region?
  bool Inferable(const std::string& object, const perception::Observation& obs, const std::optional<std::string>& believed,
                 const UserProfile& rater) const {
    const size_t rule = rater.RuleIndex(library_.Get(object));
    const char region = rater.rules[rule].region;
    // an object of the same rule shown where that rule puts it
    auto shows_rule = [&](const std::string& name, std::optional<char> at) {
      const auto* info = library_.Find(name);
      return name != object && info && at == region && rater.RuleIndex(*info) == rule;
    };
    const auto& desk = world_->manifest().desk;
    for (const auto& d : obs.detections) {
      const auto truth = truth_of_label_.find(d.label);
      if (truth != truth_of_label_.end() && shows_rule(truth->second, desk.RegionAt(d.position_world_m.x(), d.position_world_m.y()))) return true;
    }
    if (store_ && believed && options_.config == reasoning::AblationConfig::kS3) {
      // β keeps perceived labels: the objects they were when last seen
      for (const auto& o : store_->Summarize(*believed).objects) {
        const auto truth = ever_truth_of_label_.find(o.object_name);
        if (o.modal_region && truth != ever_truth_of_label_.end() && shows_rule(truth->second, o.modal_region)) return true;
      }
    }
    return false;
  }

  const EpisodeScript& script_;
  const std::map<std::string, UserProfile>& users_;
  const RunOptions& options_;
  reasoning::Reasoner& reasoner_;
  const sim::ObjectLibrary& library_;
  std::unique_ptr<sim::Renderer>* renderer_between_runs_;  // where the renderer comes from and goes back to (or null)
  uint64_t base_seed_;
  std::mt19937_64 rng_;
  std::unique_ptr<reasoning::Reasoner> oracle_, majority_;  // the baselines (when options.baselines)
  std::optional<std::string> truth_;  // the oracle's ground truth for the decision being made
  std::optional<sim::World> world_;
  std::unique_ptr<sim::Renderer> renderer_;
  std::unique_ptr<perception::Perception> perception_;
  std::optional<sim::DepthNoise> depth_noise_;
  std::optional<perception::Observation> last_look_;  // the last fresh observation, whether the world rested then,
  bool looked_at_rest_ = false;                       // and the world's revision at the time
  uint64_t look_revision_ = 0;
  sim::Frame last_frame_;           // the latest desk frame (with the camera's errors) and ...
  cv::Mat last_clean_depth_;        // ... its depth without them (the oracle's ground truth)
  std::map<std::string, std::string> truth_of_label_;       // perceived label -> object, in the latest look
  std::map<std::string, std::string> ever_truth_of_label_;  // ... in any look of this run (for β's labels)
  std::set<std::string> added_this_task_;                   // objects an `add` step put on the desk in this task
  std::unique_ptr<identity::Identifier> identity_;
  bool identity_sees_faces_ = false;  // false: the oracle (no face frames rendered)
  std::mt19937_64 face_rng_;          // the face conditions of each face frame
  int face_countdown_ = 0;            // physics steps to the next face frame
  std::optional<sim::VideoRecorder> video_;  // the run's video (RunOptions::video_dir), with its overlay:
  std::string overlay_step_, overlay_decision_, overlay_rating_;  // the step being done, the latest decision and its rating
  std::unique_ptr<planning::Executor> executor_;
  std::optional<Eigen::Isometry3d> desk_camera_pose_;  // calibrated (the arm), or the true one (kinematic)
  std::optional<memory::Store> store_;
  std::optional<pipeline::DecisionPipeline> pipeline_;
  std::optional<std::string> seated_;
  EpisodeResult result_;
};

}  // namespace

perception::ObjectTruth ObjectTruthOf(const sim::ObjectInfo& info) {
  perception::ObjectTruth t{info.name, info.category, info.color, info.shape, info.material};
  std::replace(t.class_name.begin(), t.class_name.end(), '_', ' ');
  return t;
}

perception::OracleTruth OracleTruthOf(const sim::World& world, std::function<perception::TruthFrame()> truth_now) {
  perception::OracleTruth truth;
  truth.label_names = world.SegmentationLabels();
  for (const auto& name : world.ObjectNames()) truth.objects[name] = ObjectTruthOf(world.library().Get(name));
  truth.truth_of = [truth_now = std::move(truth_now)](const perception::RgbdFrame&) { return truth_now(); };
  return truth;
}

nlohmann::json DecisionRow::ToJson() const {
  return {{"episode", episode}, {"seed", seed}, {"step", step}, {"config", config}, {"user", user}, {"believed_user", believed_user},
          {"object", object}, {"perceived", perceived}, {"is_new", is_new}, {"source", source}, {"backend", backend}, {"fallback", fallback},
          {"fallback_reason", fallback_reason}, {"next_to", next_to}, {"decided_region", decided_region},
          {"target_region", target_region}, {"target_xy_m", {target_x_m, target_y_m}}, {"status", status}, {"failure", failure},
          {"already_in_place", already_in_place}, {"rest_xy_m", {rest_x_m, rest_y_m}}, {"rest_region", rest_region},
          {"preferred_region", preferred_region}, {"analysis", analysis}, {"rationale", rationale}, {"likert", likert}, {"distance", distance},
          {"execution_likert", execution_likert}, {"execution_distance", execution_distance},
          {"draws_mean_likert", draws_mean_likert}, {"policy", policy}, {"user_split", user_split}, {"session", session},
          {"stratum", stratum}, {"lighting", lighting},
          {"latency_ms", latency_ms}, {"perception_ms", perception_ms}, {"memory_ms", memory_ms}, {"reasoning_ms", reasoning_ms},
          {"grasp", grasp}, {"plan_ms", plan_ms}, {"execution_sim_s", execution_sim_s}, {"execution_wall_s", execution_wall_s}};
}

DecisionRow DecisionRow::FromJson(const nlohmann::json& j, const std::string& where) {
  JsonReader r(j, where);
  if (!j.is_object()) r.Fail("", "a decision row must be a JSON object");
  DecisionRow d;
  for (auto [key, field] : {std::pair<const char*, std::string*>{"episode", &d.episode}, {"config", &d.config}, {"user", &d.user},
                            {"believed_user", &d.believed_user}, {"object", &d.object}, {"perceived", &d.perceived},
                            {"source", &d.source}, {"backend", &d.backend}, {"fallback_reason", &d.fallback_reason},
                            {"next_to", &d.next_to}, {"decided_region", &d.decided_region}, {"target_region", &d.target_region},
                            {"status", &d.status}, {"failure", &d.failure}, {"rest_region", &d.rest_region},
                            {"preferred_region", &d.preferred_region}, {"analysis", &d.analysis}, {"rationale", &d.rationale},
                            {"policy", &d.policy}, {"user_split", &d.user_split}, {"stratum", &d.stratum}, {"lighting", &d.lighting},
                            {"grasp", &d.grasp}}) {
    *field = r.String(key);
  }
  const int64_t seed = r.Integer("seed");
  if (seed < 0) r.Fail("seed", "must not be negative");
  d.seed = uint64_t(seed);
  for (auto [key, field] : {std::pair<const char*, int*>{"step", &d.step}, {"likert", &d.likert}, {"distance", &d.distance},
                            {"execution_likert", &d.execution_likert}, {"execution_distance", &d.execution_distance},
                            {"session", &d.session}}) {
    *field = int(r.Integer(key));
  }
  for (auto [key, field] : {std::pair<const char*, bool*>{"is_new", &d.is_new}, {"fallback", &d.fallback},
                            {"already_in_place", &d.already_in_place}}) {
    *field = r.Bool(key);
  }
  for (auto [key, field] : {std::pair<const char*, double*>{"draws_mean_likert", &d.draws_mean_likert}, {"latency_ms", &d.latency_ms},
                            {"perception_ms", &d.perception_ms}, {"memory_ms", &d.memory_ms}, {"reasoning_ms", &d.reasoning_ms},
                            {"plan_ms", &d.plan_ms}, {"execution_sim_s", &d.execution_sim_s}, {"execution_wall_s", &d.execution_wall_s}}) {
    *field = r.Number(key);
  }
  const auto target = r.Numbers("target_xy_m", 2), rest = r.Numbers("rest_xy_m", 2);
  d.target_x_m = target[0], d.target_y_m = target[1], d.rest_x_m = rest[0], d.rest_y_m = rest[1];
  return d;
}

const std::vector<std::string>& DecisionRow::WallClockFields() {
  static const std::vector<std::string> fields = {"latency_ms", "perception_ms", "memory_ms", "reasoning_ms", "plan_ms", "execution_wall_s"};
  return fields;
}

planning::CalibrationResult CalibrateDeskCamera(const sim::SceneManifest& scene, const sim::ObjectLibrary& library, uint64_t seed,
                                                int poses, double noise_m) {
  sim::WorldOptions wo;
  wo.seed = seed;
  // an empty desk (one object parked off it): the arm's poses need no planning around objects
  wo.objects = {{library.objects().front().name, std::nullopt, std::nullopt, true}};
  wo.user_present = false;
  sim::World world = sim::World::Build(scene, library, wo);
  const auto renderer = sim::Renderer::Create(world, sim::GlBackendFromEnvironment());
  if (renderer->backend() == sim::GlBackend::kNone) {
    throw std::runtime_error("calibrating the desk camera needs a GL renderer (depth frames): " + renderer->description());
  }
  planning::CalibrationOptions co;
  co.poses = poses;
  co.noise_m = noise_m;
  co.seed = seed;
  return planning::Calibrate(world, *renderer, co);
}

EpisodeResult RunEpisode(const EpisodeScript& script, const std::map<std::string, UserProfile>& users, const RunOptions& options,
                         reasoning::Reasoner& reasoner, const sim::ObjectLibrary& library,
                         std::unique_ptr<sim::Renderer>* renderer_between_runs) {
  return EpisodeRun(script, users, options, reasoner, library, renderer_between_runs).Run();
}

}  // namespace hitf::harness
