// The arm study: pick-and-place of library objects at random free targets over the whole desk,
// clear and cluttered, with the outcomes tabulated per category and grasp.
#include <algorithm>
#include <optional>
#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/output_folder.h"
#include "harness/episode.h"
#include "harness/progress.h"
#include "harness/studies/arm_study.h"
#include "harness/internal/sensing.h"
#include "harness/internal/study_util.h"
#include "perception/perception.h"
#include "stats/stats.h"
#include "planning/planning.h"

namespace hitf::harness {
namespace {

struct Trial {
  std::string object, category;
  int clutter = 0, index = 0;
  Eigen::Vector2d target = Eigen::Vector2d::Zero();
  double yaw = 0;
  planning::ExecutionOutcome outcome;
};

// a top-down tool pose at (x, y) is reachable low and high, for either gripper yaw
bool Reachable(const sim::ArmKinematics& kin, const sim::World& world, const Eigen::Vector2d& xy, double yaw) {
  const double top = world.manifest().desk.top_z_m;
  const sim::ArmJoints ready = planning::ReadyPosture(world, xy);
  for (double flip : {0.0, M_PI}) {
    const auto low = planning::SolveIk(kin, planning::TopDownTool({xy.x(), xy.y(), top + 0.02}, yaw + flip), ready, ready);
    if (!low.ok()) continue;
    if (planning::SolveIk(kin, planning::TopDownTool({xy.x(), xy.y(), top + 0.25}, yaw + flip), low.q, ready).ok()) return true;
  }
  return false;
}

nlohmann::json Summarize(const std::vector<Trial>& trials, double force_limit_n) {
  nlohmann::json j;
  int placed = 0;
  std::map<std::string, std::pair<int, int>> by_category, by_grasp;  // placed, total
  std::map<std::string, int> statuses;
  std::vector<double> plan_ms, sim_s, wall_s, rtf, err_mm, yaw_deg, force;
  int over_force = 0;
  for (const Trial& t : trials) {
    const auto& o = t.outcome;
    const bool ok = o.ok();
    placed += ok;
    by_category[t.category].first += ok, ++by_category[t.category].second;
    by_grasp[o.grasp.empty() ? "none" : o.grasp].first += ok, ++by_grasp[o.grasp.empty() ? "none" : o.grasp].second;
    ++statuses[std::string(planning::ExecutionStatusName(o.status))];
    plan_ms.push_back(1000 * o.plan_time_s);
    sim_s.push_back(o.sim_time_s);
    wall_s.push_back(o.wall_s);
    if (o.wall_s > 0) rtf.push_back(o.sim_time_s / o.wall_s);
    if (ok) err_mm.push_back(1000 * o.position_error_m), yaw_deg.push_back(o.yaw_error_deg);
    force.push_back(o.max_contact_force_n);
    over_force += o.max_contact_force_n > force_limit_n;
  }
  const double n = double(trials.size());
  j["trials"] = trials.size();
  j["placed"] = placed;
  j["success_pct"] = n > 0 ? 100.0 * placed / n : 0.0;
  for (const auto& [c, v] : by_category) j["by_category"][c] = {{"placed", v.first}, {"trials", v.second}, {"success_pct", 100.0 * v.first / v.second}};
  for (const auto& [g, v] : by_grasp) j["by_grasp"][g] = {{"placed", v.first}, {"trials", v.second}, {"success_pct", 100.0 * v.first / v.second}};
  j["statuses"] = statuses;
  using stats::Median;
  j["plan_ms_median"] = Median(plan_ms);
  j["plan_ms_p95"] = stats::NearestRankQuantile(plan_ms, 0.95);
  j["sim_s_median"] = Median(sim_s);
  j["wall_s_median"] = Median(wall_s);
  j["real_time_factor_median"] = Median(rtf);
  j["position_error_mm_median"] = Median(err_mm);
  j["position_error_mm_p95"] = stats::NearestRankQuantile(err_mm, 0.95);
  j["yaw_error_deg_median"] = Median(yaw_deg);
  j["contact_force_n_median"] = Median(force);
  j["contact_force_n_p95"] = stats::NearestRankQuantile(force, 0.95);
  j["contact_force_n_max"] = force.empty() ? 0.0 : *std::max_element(force.begin(), force.end());
  j["trials_over_force_limit"] = over_force;
  return j;
}

// random poses for a footprint on the desk, clear of `obstacles` (and of where the footprint is
// now, for a target), reachable top-down low and high; draws rejected are counted
struct PoseSampler {
  PoseSampler(const sim::ArmKinematics& kin, const sim::World& world, const geometry::Desk& desk,
              const planning::ExecutorConfig& config, std::mt19937_64& rng)
      : kin(kin), world(world), desk(desk), config(config), rng(rng), ux(-desk.size_xy_m.x() / 2, desk.size_xy_m.x() / 2),
        uy(-desk.size_xy_m.y() / 2, desk.size_xy_m.y() / 2), uyaw(-M_PI, M_PI) {}

  std::optional<std::pair<Eigen::Vector2d, double>> operator()(const geometry::Footprint& footprint,
                                                               const std::vector<planning::SeenObject>& obstacles,
                                                               bool away_from_current, bool need_reach, int* rejected_unreachable,
                                                               int* rejected_occupied) {
    for (int draw = 0; draw < 500; ++draw) {
      geometry::Footprint at = footprint;
      at.center_xy_m = desk.center_xy_m + Eigen::Vector2d(ux(rng), uy(rng));
      at.yaw_rad = uyaw(rng);
      if (!desk.Contains(at, config.workspace_margin_m)) continue;
      bool free = !away_from_current || !at.Overlaps(footprint, 0.01);
      for (const auto& o : obstacles) free = free && !at.Overlaps(o.footprint, 0.01);
      if (!free) {
        ++*rejected_occupied;
        continue;
      }
      if (need_reach && !Reachable(kin, world, at.center_xy_m, at.yaw_rad)) {
        ++*rejected_unreachable;
        continue;
      }
      return std::make_pair(at.center_xy_m, at.yaw_rad);
    }
    return std::nullopt;
  }

  const sim::ArmKinematics& kin;
  const sim::World& world;
  const geometry::Desk& desk;
  const planning::ExecutorConfig& config;
  std::mt19937_64& rng;
  std::uniform_real_distribution<double> ux, uy, uyaw;
};

// the robot's eyes for poses "perceived": one desk look through perception, with the desk
// camera's depth errors, at the camera pose the calibration found (as in an episode run)
class DeskEye {
 public:
  DeskEye(const ArmEvalOptions& options, const sim::SceneManifest& manifest, const sim::ObjectLibrary& library) {
    if (perception::PerceptionNeedsGroundTruth(options.perception)) {
      throw InputError("arm-eval", "perception", "'" + options.perception + "' reads ground truth: use --poses truth for that");
    }
    perception::PerceptionSetup setup;
    setup.desk = manifest.desk;
    perception_ = perception::MakePerception(options.perception, setup);
    camera_pose_ = CalibrateDeskCamera(manifest, library, DeskCalibrationSeed(options.scene)).world_T_camera;  // an ablation's fit
  }

  /// Looks at `world` from now on (a new desk), its depth errors seeded by `seed`.
  void Watch(const sim::World& world, uint64_t seed) {
    renderer_ = renderer_ ? sim::Renderer::Rebind(std::move(renderer_), world) : sim::Renderer::Create(world, sim::GlBackendFromEnvironment());
    if (renderer_->backend() == sim::GlBackend::kNone) throw std::runtime_error("--poses perceived needs a GL renderer; got " + renderer_->description());
    noise_.emplace(sim::DepthNoiseOptions{}, seed);
  }

  /// What one look tells the arm: `object` (none when no detection is it) and the others.
  std::pair<std::optional<planning::SeenObject>, std::vector<planning::SeenObject>> Look(const sim::World& world, const std::string& object) {
    sim::Frame frame = renderer_->Render(world, "desk_rgbd", {true, true, true});
    noise_->Apply(world, frame);
    geometry::CameraModel camera = frame.camera;
    camera.T_world_cam = camera_pose_;
    const perception::Observation seen = perception_->Observe({camera, frame.sim_time_s, frame.rgb, frame.depth_m});
    std::optional<planning::SeenObject> target;
    std::vector<planning::SeenObject> others;
    for (const auto& d : seen.detections) {
      planning::SeenObject o{d.label, d.footprint, d.height_m};
      if (!target && internal::ObjectAt(world, d.position_world_m.head<2>()) == object) {
        o.name = object;
        target = o;
      } else {
        others.push_back(std::move(o));
      }
    }
    return {target, others};
  }

 private:
  std::unique_ptr<perception::Perception> perception_;
  Eigen::Isometry3d camera_pose_ = Eigen::Isometry3d::Identity();
  std::unique_ptr<sim::Renderer> renderer_;
  std::optional<sim::DepthNoise> noise_;
};

// the study's running state, shared by its runs (one per object and clutter level)
struct ArmRun {
  const ArmEvalOptions& options;
  const sim::SceneManifest& manifest;
  const sim::ObjectLibrary& library;
  const ProgressFn& progress;
  planning::ExecutorConfig& config;
  std::optional<DeskEye> eye;  // poses "perceived" only
  std::vector<Trial> trials;
  int unreachable = 0, occupied = 0, starts_moved = 0;
  int total = 0, done = 0;
};

// a desk with `object` and `clutter` others, distinct, drawn from the library by `rng`
sim::World BuildClutteredWorld(const ArmRun& run, const std::string& object, int clutter, uint64_t seed, std::mt19937_64& rng) {
  std::vector<std::string> others;
  for (const auto& o : run.library.objects()) {
    if (o.name != object) others.push_back(o.name);
  }
  std::shuffle(others.begin(), others.end(), rng);
  sim::WorldOptions wo;
  wo.seed = seed;
  wo.user_present = false;
  wo.objects.push_back({object, std::nullopt, std::nullopt});
  for (int k = 0; k < clutter && k < int(others.size()); ++k) wo.objects.push_back({others[size_t(k)], std::nullopt, std::nullopt});
  return sim::World::Build(run.manifest, run.library, wo);
}

// the object starts where the layout put it if the arm reaches it there, else at a random
// reachable free pose (this study measures the arm, not the layout); false if there is none
bool MoveStartIntoReach(sim::World& world, const sim::ArmKinematics& kin, const std::string& object, PoseSampler& draw_pose,
                        int* starts_moved) {
  const planning::SeenObject seen = planning::SeenFromTruth(world, object);
  if (!Reachable(kin, world, seen.footprint.center_xy_m, seen.footprint.yaw_rad)) {
    ++*starts_moved;
    int ignored = 0;
    const auto start = draw_pose(seen.footprint, planning::SeenOthersFromTruth(world, object), false, true, &ignored, &ignored);
    if (!start) return false;
    // the footprint's centre is not the object's origin: shift by the difference
    const sim::ObjectState now = world.ObjectStateOf(object);
    const Eigen::Vector2d offset = now.position_world_m.head<2>() - seen.footprint.center_xy_m;
    const double turn = start->second - seen.footprint.yaw_rad;
    const Eigen::Vector2d origin = start->first + Eigen::Rotation2Dd(turn) * offset;
    world.SetObjectPose(object, origin, now.yaw_rad + turn);
    world.Step(int(0.3 / world.timestep_s()));
  }
  return true;
}

// one desk for the `oi`-th object at one clutter level, and its `targets` trials
void RunObject(ArmRun& run, size_t oi, const std::string& object, int clutter) {
  const ArmEvalOptions& options = run.options;
  const uint64_t seed = options.seed * 1000003 + oi * 101 + uint64_t(clutter);
  std::mt19937_64 rng(seed);
  sim::World world = BuildClutteredWorld(run, object, clutter, seed, rng);
  sim::ArmKinematics kin(world);
  const sim::ObjectInfo& info = run.library.Get(object);
  run.config.seed = seed;
  auto executor = planning::MakeExecutor(options.executor, run.config);
  PoseSampler draw_pose(kin, world, run.manifest.desk, run.config, rng);
  if (!MoveStartIntoReach(world, kin, object, draw_pose, &run.starts_moved)) return;
  if (run.eye) run.eye->Watch(world, SubSeed(seed, "arm_eval.depth_noise"));
  const sim::ObjectState start = world.ObjectStateOf(object);
  for (int t = 0; t < options.targets; ++t) {
    // each trial starts from the object's starting pose with the arm at home
    world.SetObjectPose(object, start.position_world_m.head<2>(), start.yaw_rad);
    world.SetArmPose(world.arm().home_rad);
    world.SetGripperTarget(world.arm().gripper_open_gap_m, world.arm().gripper_max_force_n);
    world.SetSuction(false);
    world.Step(int(0.3 / world.timestep_s()));
    // what the arm is told: the truth, or one look's detections (the target drawn free among
    // them, as the episode's target chooser sees the desk)
    std::optional<planning::SeenObject> seen = planning::SeenFromTruth(world, object);
    std::vector<planning::SeenObject> obstacles = planning::SeenOthersFromTruth(world, object);
    const geometry::Footprint true_footprint = seen->footprint;
    if (run.eye) std::tie(seen, obstacles) = run.eye->Look(world, object);
    // a free target anywhere on the desk: whether the arm reaches it is what the trial measures
    const auto target = draw_pose(seen ? seen->footprint : true_footprint, obstacles, true, false, &run.unreachable, &run.occupied);
    if (!target) continue;
    planning::PlaceRequest request;
    request.object = object;
    request.target_xy_m = target->first;
    request.yaw_rad = target->second;
    request.seen = seen;
    request.obstacles = obstacles;
    Trial trial;
    trial.object = object;
    trial.category = info.category;
    trial.clutter = clutter;
    trial.index = t;
    trial.target = target->first;
    trial.yaw = target->second;
    trial.outcome = executor->Place(world, request);
    run.trials.push_back(std::move(trial));
    if (run.progress) run.progress(++run.done, run.total, object);
  }
}

// eval.json, summary.md and trials.csv in `out` (its staging folder)
void WriteArmResults(const std::filesystem::path& out, const nlohmann::json& eval, const std::vector<Trial>& trials) {
  sim::WriteTextFile(out / "eval.json", eval.dump(2) + "\n");
  sim::WriteTextFile(out / "summary.md", ArmEvalMarkdown(eval));
  std::ostringstream csv;
  csv << "object,category,clutter,trial,target_x_m,target_y_m,target_yaw_deg,status,grasp,attempts,plans,plan_ms,sim_s,wall_s,"
         "position_error_mm,yaw_error_deg,max_contact_force_n,contact_object,detail\n";
  for (const Trial& t : trials) {
    const auto& o = t.outcome;
    std::string detail = o.detail;
    std::replace(detail.begin(), detail.end(), ',', ';');
    csv << t.object << "," << t.category << "," << t.clutter << "," << t.index << "," << t.target.x() << "," << t.target.y() << ","
        << t.yaw * 180 / M_PI << "," << planning::ExecutionStatusName(o.status) << "," << o.grasp << "," << o.attempts << ","
        << o.plans << "," << 1000 * o.plan_time_s << "," << o.sim_time_s << "," << o.wall_s << "," << 1000 * o.position_error_m
        << "," << o.yaw_error_deg << "," << o.max_contact_force_n << "," << o.contact_object << "," << detail << "\n";
  }
  sim::WriteTextFile(out / "trials.csv", csv.str());
}

}  // namespace

nlohmann::json EvaluateArm(const ArmEvalOptions& options, const ProgressFn& progress) {
  // the output folder is checked and locked before the trials, and written whole or not at all
  std::optional<StagedFolder> staged;
  if (!options.out.empty()) staged.emplace(options.out, "arm-eval");
  const sim::SceneManifest manifest = sim::SceneManifest::Resolve(options.scene);
  const sim::ObjectLibrary library = sim::ObjectLibrary::LoadDefault();
  std::vector<std::string> objects = options.objects;
  if (objects.empty()) {
    for (const auto& o : library.objects()) objects.push_back(o.name);
  }
  for (const auto& o : objects) library.Get(o);  // names an unknown object
  if (options.targets < 1) throw InputError("arm-eval", "targets", "must be at least 1");
  planning::ExecutorConfig config;
  config.planner.planner = options.planner;
  if (options.poses != "truth" && options.poses != "perceived") {
    throw InputError("arm-eval", "poses", "'" + options.poses + "' is neither truth nor perceived");
  }
  ArmRun run{options, manifest, library, progress, config};
  if (options.poses == "perceived") run.eye.emplace(options, manifest, library);
  run.total = int(objects.size() * options.clutter.size()) * options.targets;
  for (size_t oi = 0; oi < objects.size(); ++oi) {
    for (int clutter : options.clutter) RunObject(run, oi, objects[oi], clutter);
  }
  const std::vector<Trial>& trials = run.trials;
  nlohmann::json eval;
  eval["scene"] = options.scene;
  eval["executor"] = options.executor;
  eval["planner"] = options.planner;
  eval["seed"] = options.seed;
  eval["objects"] = objects.size();
  eval["targets_per_object"] = options.targets;
  eval["pose_source"] = options.poses == "truth" ? "ground_truth" : "perceived";
  if (options.poses == "perceived") eval["perception"] = options.perception;
  eval["contact_force_limit_n"] = config.contact_force_limit_n;
  eval["target_draws_occupied"] = run.occupied;
  eval["starts_moved_into_reach"] = run.starts_moved;
  for (int clutter : options.clutter) {
    std::vector<Trial> subset;
    for (const Trial& t : trials) {
      if (t.clutter == clutter) subset.push_back(t);
    }
    eval["by_clutter"][std::to_string(clutter)] = Summarize(subset, config.contact_force_limit_n);
  }
  if (staged) {
    WriteArmResults(staged->path(), eval, trials);
    staged->Commit();
  }
  return eval;
}

std::string ArmEvalMarkdown(const nlohmann::json& eval) {
  std::ostringstream md;
  md << std::fixed;
  md.precision(1);
  md << "# Arm study\n\n" << eval["objects"].get<int>() << " objects x " << eval["targets_per_object"].get<int>()
     << " random free targets over the whole desk, executor `" << eval["executor"].get<std::string>() << "`, planner `"
     << eval["planner"].get<std::string>() << "`, object poses "
     << (eval["pose_source"] == "ground_truth" ? std::string("from ground truth")
                                                : "as perceived (perception `" + eval.value("perception", std::string()) + "`, one desk look before each trial)")
     << ". Target draws rejected as taken: "
     << eval["target_draws_occupied"].get<int>() << ". Starts out of the arm's reach moved into it: "
     << eval["starts_moved_into_reach"].get<int>() << ".\n\n";
  md << "| other objects | trials | success | plan ms (median / p95) | sim s | wall s | real time x | error mm (median / p95) | yaw err deg | force N (p95 / max) | over " 
     << eval["contact_force_limit_n"].get<double>() << " N |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [clutter, s] : eval["by_clutter"].items()) {
    md << "| " << clutter << " | " << s["trials"].get<int>() << " | " << s["success_pct"].get<double>() << " % | "
       << s["plan_ms_median"].get<double>() << " / " << s["plan_ms_p95"].get<double>() << " | " << s["sim_s_median"].get<double>()
       << " | " << s["wall_s_median"].get<double>() << " | " << s["real_time_factor_median"].get<double>() << " | "
       << s["position_error_mm_median"].get<double>() << " / " << s["position_error_mm_p95"].get<double>() << " | "
       << s["yaw_error_deg_median"].get<double>() << " | " << s["contact_force_n_p95"].get<double>() << " / "
       << s["contact_force_n_max"].get<double>() << " | " << s["trials_over_force_limit"].get<int>() << " |\n";
  }
  for (const auto& [clutter, s] : eval["by_clutter"].items()) {
    md << "\n## " << clutter << " other objects\n\nOutcomes: ";
    bool first = true;
    for (const auto& [status, count] : s["statuses"].items()) {
      md << (first ? "" : ", ") << status << " " << count.get<int>();
      first = false;
    }
    md << ".\n\n| grasp | trials | success |\n|---|---|---|\n";
    for (const auto& [g, v] : s["by_grasp"].items()) {
      md << "| " << g << " | " << v["trials"].get<int>() << " | " << v["success_pct"].get<double>() << " % |\n";
    }
    md << "\n| category | trials | success |\n|---|---|---|\n";
    for (const auto& [c, v] : s["by_category"].items()) {
      md << "| " << c << " | " << v["trials"].get<int>() << " | " << v["success_pct"].get<double>() << " % |\n";
    }
  }
  return md.str();
}

}  // namespace hitf::harness
