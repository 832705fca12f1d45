// hitf pick-place | calibrate: the arm on its own (isolated from perception: the object's pose
// comes from the scene's ground truth, and the command says so).
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>

#include "app/internal/args.h"
#include "app/internal/commands.h"
#include "app/internal/study_args.h"
#include "harness/studies/arm_study.h"
#include "planning/planning.h"
#include "sim/sim.h"

namespace hitf::app {
namespace {

sim::GlBackend GlOf(const Args& args) {
  return args.Get("gl") ? sim::ParseGlBackend(*args.Get("gl")) : sim::GlBackendFromEnvironment(sim::GlBackend::kAuto);
}

sim::World BuildWorld(const Args& args) {
  const sim::SceneManifest manifest = sim::SceneManifest::Resolve(args.Require("scene"));
  sim::WorldOptions options;
  options.seed = uint64_t(args.Integer("seed", 0, std::numeric_limits<long long>::max()));
  if (args.Get("objects")) {
    for (const auto& n : args.List("objects")) options.objects.push_back({n, std::nullopt, std::nullopt});
  }
  if (auto l = args.Get("lighting")) options.lighting = *l;
  return sim::World::Build(manifest, sim::ObjectLibrary::LoadDefault(), options);
}

}  // namespace

int PickPlaceCommand(int argc, char** argv, int first) {
  const std::vector<OptionSpec> specs = {
      {"scene", "NAME|PATH", "shipped scene name, manifest .json or MJCF .xml", "desk_default"},
      {"objects", "A,B,...", "objects to place instead of the scene's default set", ""},
      {"seed", "N", "layout seed (and the planner's)", "0"},
      {"lighting", "PRESET", "lighting preset", ""},
      {"object", "NAME", "the object to move", ""},
      {"target", "X,Y[,YAW_DEG]", "where its footprint's centre goes (world frame, metres) and its yaw", ""},
      {"executor", "NAME", "arm | kinematic", "arm"},
      {"planner", "NAME", "OMPL planner (" + JoinNames(planning::PlannerNames()) + ")", "RRTConnect"},
      {"grasp", "KIND", "auto | pinch | suction (arm)", "auto"},
      {"video", "FILE.mp4", "write the overview camera as MP4", ""},
      {"gl", "BACKEND", "auto | egl | osmesa for --video (or $HITF_GL)", ""},
      {"json", "", "print the outcome as JSON", ""},
  };
  return RunCommand(specs, argc, argv, first, 0, {"hitf pick-place [--scene S] [--objects LIST] [--seed N] --object NAME --target X,Y[,YAW_DEG] [--video FILE.mp4] [--json]",
      "One pick-and-place. The object's pose comes from the scene's ground truth (this isolates\n"
      "the arm from perception); the outcome, plan time, sim time and the final pose error are\n"
      "printed. Exit 0 when the object was placed, 4 when the arm reported another outcome."},
      [&](const Args& args) -> int {
    const std::string object = args.Require("object");
    const std::vector<double> target = args.Numbers("target", 2, 3, "X,Y[,YAW_DEG]");
    planning::ExecutorConfig config;
    config.planner.planner = args.Require("planner");
    const auto planners = planning::PlannerNames();
    if (std::find(planners.begin(), planners.end(), config.planner.planner) == planners.end()) {
      throw UsageError("--planner: unknown planner '" + config.planner.planner + "' (valid: " + JoinNames(planners) + ")");
    }
    config.grasp = args.Require("grasp");
    if (config.grasp != "auto" && config.grasp != "pinch" && config.grasp != "suction") {
      throw UsageError("--grasp: unknown grasp '" + config.grasp + "' (valid: auto, pinch, suction)");
    }
    sim::World world = BuildWorld(args);
    world.ObjectStateOf(object);  // names the object if it is not in the scene
    config.seed = world.seed();
    auto executor = planning::MakeExecutor(args.Require("executor"), config);
    std::unique_ptr<sim::Renderer> renderer;
    std::unique_ptr<sim::VideoRecorder> video;
    if (auto path = args.Get("video")) {
      renderer = sim::Renderer::Create(world, GlOf(args));
      if (renderer->backend() == sim::GlBackend::kNone) throw std::runtime_error("--video needs a GL backend: " + renderer->description());
      video = std::make_unique<sim::VideoRecorder>(*path, *renderer, world, "overview", 25);
      executor->SetObserver([&](const sim::World& w) { video->Frame(w); }, 1.0 / 25);
    }
    planning::PlaceRequest request;
    request.object = object;
    request.target_xy_m = {target[0], target[1]};
    request.yaw_rad = target.size() > 2 ? target[2] * M_PI / 180 : planning::SeenFromTruth(world, object).footprint.yaw_rad;
    request.seen = planning::SeenFromTruth(world, object);
    request.obstacles = planning::SeenOthersFromTruth(world, object);
    const planning::ExecutionOutcome outcome = executor->Place(world, request);
    nlohmann::json j = outcome.ToJson();
    j["executor"] = executor->name();
    j["object"] = object;
    j["target"] = {{"x_m", target[0]}, {"y_m", target[1]}, {"yaw_deg", request.yaw_rad * 180 / M_PI}};
    j["seed"] = world.seed();
    j["pose_source"] = "ground_truth";
    if (video) j["video_frames"] = video->frames();
    if (args.Flag("json")) {
      std::cout << JsonText(j, 2) << "\n";
    } else {
      std::cout << object << ": " << planning::ExecutionStatusName(outcome.status)
                << (outcome.detail.empty() ? "" : " (" + outcome.detail + ")") << "; grasp " << outcome.grasp << ", "
                << outcome.attempts << " attempt(s), " << outcome.plans << " plan(s) in " << 1000 * outcome.plan_time_s
                << " ms; " << outcome.sim_time_s << " s simulated in " << outcome.wall_s << " s wall ("
                << (outcome.wall_s > 0 ? outcome.sim_time_s / outcome.wall_s : 0) << "x real time); final error "
                << 1000 * outcome.position_error_m << " mm, " << outcome.yaw_error_deg << " deg\n";
    }
    return outcome.ok() ? 0 : 4;
  });
}

int CalibrateCommand(int argc, char** argv, int first) {
  const std::vector<OptionSpec> specs = {
      {"scene", "NAME|PATH", "shipped scene name, manifest .json or MJCF .xml", "desk_default"},
      {"objects", "A,B,...", "objects on the desk instead of the scene's default set", ""},
      {"seed", "N", "layout seed, poses and noise", "0"},
      {"poses", "N", "arm poses to observe the marker in", "20"},
      {"noise-mm", "X", "Gaussian noise (per axis, mm) on each observed marker centre", "1"},
      {"camera", "NAME", "the camera to calibrate", "desk_rgbd"},
      {"gl", "BACKEND", "auto | egl | osmesa (or $HITF_GL)", ""},
      {"json", "", "print the result as JSON", ""},
  };
  return RunCommand(specs, argc, argv, first, 0, {"hitf calibrate [--poses N] [--noise-mm X] [--json]",
      "Camera -> robot base calibration: the arm shows its marker to the camera at N poses, the\n"
      "marker's centre is found in the depth image, and the rigid transform is fitted (Umeyama).\n"
      "Prints the fitted transform and its error against the scene's ground truth."},
      [&](const Args& args) -> int {
    planning::CalibrationOptions options;
    options.poses = int(args.Integer("poses", 4, 1000));
    options.noise_m = args.Number("noise-mm", 0, 100) / 1000;
    options.camera = args.Require("camera");
    sim::World world = BuildWorld(args);
    world.Camera(options.camera);
    options.seed = world.seed() + 1;
    auto renderer = sim::Renderer::Create(world, GlOf(args));
    if (renderer->backend() == sim::GlBackend::kNone) throw std::runtime_error("calibration needs a GL backend: " + renderer->description());
    const planning::CalibrationResult r = planning::Calibrate(world, *renderer, options);
    nlohmann::json j = r.ToJson();
    j["camera"] = options.camera;
    j["noise_mm"] = 1000 * options.noise_m;
    j["poses_requested"] = options.poses;
    if (args.Flag("json")) {
      std::cout << JsonText(j, 2) << "\n";
    } else {
      std::cout << "calibrated " << options.camera << " from " << r.poses_used << " of " << r.poses_tried << " poses: error "
                << 1000 * r.translation_error_m << " mm, " << r.rotation_error_deg << " deg (fit residual "
                << 1000 * r.rms_residual_m << " mm rms)\n";
    }
    return 0;
  });
}

}  // namespace hitf::app

namespace hitf::app {

int ArmEvalCommand(int argc, char** argv, int first) {
  const std::vector<OptionSpec> specs = {
      {"scene", "NAME|PATH", "shipped scene name or manifest", "desk_default"},
      {"objects", "A,B,...", "library objects to move (default: all)", ""},
      {"targets", "N", "random free targets (over the whole desk) per object and clutter level", "10"},
      {"clutter", "LIST", "numbers of other objects on the desk", "0,10"},
      {"executor", "NAME", "arm | kinematic", "arm"},
      {"planner", "NAME", "OMPL planner (" + JoinNames(planning::PlannerNames()) + ")", "RRTConnect"},
      {"seed", "N", "desks and targets", "1"},
      {"poses", "truth|perceived", "what the arm is told of the objects: the true poses, or one desk look's detections (as in an episode)", "truth"},
      {"perception", "NAME", "perception backend for --poses perceived (a backend that reads ground truth is refused)", "embedded"},
      {"out", "DIR", "eval.json, summary.md, trials.csv", ""},
      {"json", "", "print eval.json instead of the tables", ""},
  };
  return RunCommand(specs, argc, argv, first, 0, {"hitf arm-eval [--objects LIST] [--targets N] [--clutter 0,10] --out DIR [--json]",
      "The arm study: each object picked and placed at random free targets over the whole desk, on a clear desk and\n"
      "among other objects (poses from ground truth, or as one desk look perceives them), tabulated per clutter level,\n"
      "category and grasp."},
      [&](const Args& args) -> int {
    harness::ArmEvalOptions o;
    o.scene = args.Require("scene");
    if (args.Get("objects")) o.objects = args.List("objects");
    o.targets = int(args.Integer("targets", 1, 100000));
    o.clutter.clear();
    for (const auto& c : args.List("clutter")) {
      try {
        size_t used = 0;
        const int n = std::stoi(c, &used);
        if (used != c.size() || n < 0 || n > 40) throw std::invalid_argument(c);
        o.clutter.push_back(n);
      } catch (const std::exception&) {
        throw UsageError("--clutter: '" + c + "' is not a number of objects from 0 to 40");
      }
    }
    o.executor = args.Require("executor");
    planning::MakeExecutor(o.executor);  // names the valid backends
    o.planner = args.Require("planner");
    const auto planners = planning::PlannerNames();
    if (std::find(planners.begin(), planners.end(), o.planner) == planners.end()) {
      throw UsageError("--planner: unknown planner '" + o.planner + "' (valid: " + JoinNames(planners) + ")");
    }
    o.seed = uint64_t(args.Integer("seed", 0, std::numeric_limits<long long>::max()));
    o.poses = args.Require("poses");
    if (o.poses != "truth" && o.poses != "perceived") throw UsageError("--poses: '" + o.poses + "' is neither truth nor perceived");
    o.perception = args.Require("perception");
    o.out = args.Require("out");
    const auto eval = harness::EvaluateArm(o, Progress("hitf arm-eval"));
    if (args.Flag("json")) std::cout << JsonText(eval, 2) << "\n";
    else std::cout << harness::ArmEvalMarkdown(eval);
    return 0;
  });
}

}  // namespace hitf::app
