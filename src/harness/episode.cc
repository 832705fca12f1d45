// One episode run: the world and the system under test set up, the script acted out by the
// simulated users, the system's tidies decided, executed and rated, and what was recorded.
#include <algorithm>
#include <chrono>

#include "harness/episode.h"
#include "harness/internal/decision_loop.h"
#include "harness/internal/episode_state.h"
#include "harness/internal/recorder.h"
#include "harness/internal/sensing.h"
#include "harness/internal/simulated_user.h"

namespace hitf::harness {
namespace {

// everything one run holds, and the order in which it is built
class EpisodeRun {
 public:
  EpisodeRun(const EpisodeScript& script, const std::map<std::string, UserProfile>& users, const RunOptions& options,
             reasoning::Reasoner& reasoner, const sim::ObjectLibrary& library, std::unique_ptr<sim::Renderer>* renderer_between_runs)
      : s_(script, users, options, library), reasoner_(reasoner), renderer_between_runs_(renderer_between_runs) {}

  EpisodeResult Run() {
    const auto wall_start = std::chrono::steady_clock::now();
    {
      auto timed = s_.result.stages.Time("setup");
      BuildWorld();
      sensing_.emplace(s_);
      StartExecutor();
      OpenStore();
      recorder_.StartVideo([this] { return sensing_->BelievedNow(); });
      sensing_->OnFaceBeat([this] { recorder_.VideoFrame(); });
      sensing_->StartIdentity();
      StartPipeline();
    }
    internal::SimulatedUsers people(s_, *sensing_);
    internal::DecisionLoop system(s_, *sensing_, recorder_);
    const auto& steps = s_.script.steps;
    for (size_t i = 0; i < steps.size(); ++i) {
      // earlier sessions matter only to β; without one (S1, S2) they change nothing the run sees
      // (each visit draws from its own stream), so they are skipped
      if (steps[i].earlier_session && !s_.HasStore()) continue;
      recorder_.SetStep("step " + std::to_string(i + 1) + "/" + std::to_string(steps.size()) + ": " + std::string(StepKindName(steps[i].kind)) +
                        (steps[i].earlier_session ? " (earlier session)" : ""));
      if (steps[i].kind == StepKind::kTidy) system.Tidy(int(i));
      else people.Act(int(i), steps[i]);
    }
    recorder_.FinishVideo();  // the file is complete before the run returns
    s_.result.sim_time_s = s_.world->time_s();
    s_.result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    s_.result.snapshots_committed = s_.pipeline->snapshots_committed();
    if (renderer_between_runs_) *renderer_between_runs_ = std::move(s_.renderer);
    return std::move(s_.result);
  }

 private:
  // the world with every object the episode ever uses (those that appear later wait off the desk,
  // so every config builds the same world, earlier sessions' objects included), and its renderer
  void BuildWorld() {
    const auto manifest = sim::SceneManifest::Resolve(s_.script.scene);
    sim::WorldOptions wo;
    wo.seed = s_.world_seed;
    for (const auto& name : s_.script.AllObjects()) {
      const bool later = std::find(s_.script.objects.begin(), s_.script.objects.end(), name) == s_.script.objects.end();
      wo.objects.push_back({name, std::nullopt, std::nullopt, later});
    }
    wo.lighting = s_.options.lighting.value_or(s_.script.lighting);
    wo.user_present = false;
    s_.world.emplace(sim::World::Build(manifest, s_.library, wo));
    s_.renderer = renderer_between_runs_ && *renderer_between_runs_
                      ? sim::Renderer::Rebind(std::move(*renderer_between_runs_), *s_.world)
                      : sim::Renderer::Create(*s_.world, sim::GlBackendFromEnvironment());
    s_.result.renderer = s_.renderer->description();
  }

  // the executor; the arm acts on what perception sees through the desk camera's calibrated pose
  void StartExecutor() {
    planning::ExecutorConfig ec;
    ec.seed = SubSeed(s_.base_seed, "harness.planner");
    s_.executor = planning::MakeExecutor(s_.options.executor, ec);
    if (!planning::ExecutorNeedsCalibration(s_.options.executor)) return;
    if (s_.options.calibrated_desk_camera) {
      s_.desk_camera_pose = *s_.options.calibrated_desk_camera;
      return;
    }
    const auto calibration = CalibrateDeskCamera(s_.world->manifest(), s_.library, SubSeed(s_.base_seed, "harness.calibration"));
    s_.desk_camera_pose = calibration.world_T_camera;
    s_.result.calibration = calibration.ToJson();
  }

  // β, a fresh file per run, where the config keeps one (S3)
  void OpenStore() {
    if (!s_.HasStore()) return;
    std::filesystem::create_directories(s_.options.store_dir);
    const auto path = SafeChildPath(s_.options.store_dir, s_.RunFileName(".db"), "episode '" + s_.script.name + "' store");
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path.string() + suffix);
    s_.store.emplace(memory::Store::Open(path));
  }

  void StartPipeline() {
    pipeline::PipelineOptions po;
    po.config = s_.options.config;
    po.scope = s_.options.new_only ? pipeline::DecideScope::kNewOnly : pipeline::DecideScope::kAll;
    po.commit_policy = s_.options.commit_policy;
    po.episode = s_.script.name;
    s_.pipeline.emplace(po, reasoner_, s_.store ? &*s_.store : nullptr, s_.world->manifest().desk);
  }

  internal::EpisodeState s_;
  reasoning::Reasoner& reasoner_;
  std::unique_ptr<sim::Renderer>* renderer_between_runs_;  // where the renderer comes from and goes back to (or null)
  std::optional<internal::Sensing> sensing_;
  internal::Recorder recorder_{s_};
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
