// hitf dataset | perceive | perception-eval
#include <iostream>
#include <limits>

#include "app/internal/args.h"
#include "app/internal/plots.h"
#include "app/internal/commands.h"
#include "app/internal/perception_args.h"
#include "app/internal/study_args.h"
#include "harness/episode.h"
#include "harness/studies/perception_study.h"
#include "sim/sim.h"

namespace hitf::app {
namespace {

std::vector<OptionSpec> RandomDeskSpecs() {
  return {
      {"scene", "NAME|PATH", "the scene whose desk is randomized", "desk_default"},
      {"min-objects", "N", "fewest objects on a desk", "3"},
      {"max-objects", "N", "most objects on a desk", "12"},
      {"no-depth-noise", "", "depth without a structured-light camera's errors", ""},
      {"desk-camera-size", "WxH", "the desk camera's resolution instead of the scene's (e.g. 480x360)", ""},
  };
}

// --desk-camera-size WxH: each side 64 to 4096 pixels
std::optional<std::array<int, 2>> DeskCameraSizeFrom(const Args& args) {
  const auto text = args.Get("desk-camera-size");
  if (!text) return std::nullopt;
  const size_t x = text->find('x');
  auto side = [](const std::string& s) {
    if (s.empty() || s.size() > 4 || s.find_first_not_of("0123456789") != std::string::npos) return 0;
    return std::stoi(s);
  };
  const int w = x == std::string::npos ? 0 : side(text->substr(0, x)), h = x == std::string::npos ? 0 : side(text->substr(x + 1));
  if (w < 64 || h < 64 || w > 4096 || h > 4096) throw UsageError("--desk-camera-size must be WxH with each side 64 to 4096 pixels (got '" + *text + "')");
  return std::array<int, 2>{w, h};
}

harness::RandomDeskOptions RandomDeskFrom(const Args& args) {
  harness::RandomDeskOptions o;
  o.scene = args.Require("scene");
  o.min_objects = int(args.Integer("min-objects", 1, 60));
  o.max_objects = int(args.Integer("max-objects", 1, 60));
  if (o.max_objects < o.min_objects) throw UsageError("--max-objects must be at least --min-objects");
  o.depth_noise = !args.Flag("no-depth-noise");
  o.desk_camera_size = DeskCameraSizeFrom(args);
  return o;
}

}  // namespace

int DatasetCommand(int argc, char** argv, int first) {
  std::vector<OptionSpec> specs = {
      {"frames", "N", "frames to render", "100"},
      {"seed", "N", "the dataset's seed (desks, poses, lighting, camera jitter, noise)", "1"},
      {"lighting", "LIST", "lighting presets to vary around, in turn (default: all of the scene's)", ""},
      {"out", "DIR", "the dataset folder (created, or replaced whole if it holds an earlier dataset.json)", ""},
  };
  for (auto& s : RandomDeskSpecs()) specs.push_back(std::move(s));
  return RunCommand(specs, argc, argv, first, 0, {"hitf dataset --frames N --out DIR [--seed N] [--lighting LIST]",
      "Renders randomized desks (objects and poses, lighting intensity and colour, camera jitter,\n"
      "desk colour and texture scale, depth noise) and writes images/ (RGB PNG), depth/ (uint16 mm),\n"
      "labels/ (YOLO txt), annotations.json (COCO with polygon masks and color/shape/material\n"
      "attributes), classes.txt, crops/ (the embedded CNN's training crops, for tools/train_perception)\n"
      "and dataset.json."},
      [&](const Args& args) -> int {
    harness::DatasetOptions o;
    o.desk = RandomDeskFrom(args);
    o.frames = int(args.Integer("frames", 1, 1000000));
    o.seed = uint64_t(args.Integer("seed", 0, std::numeric_limits<long long>::max()));
    if (args.Get("lighting")) o.lighting = args.List("lighting");
    o.out = args.Require("out");
    nlohmann::json manifest;
    try {
      manifest = harness::WriteDataset(o, Progress("hitf dataset"));
    } catch (const std::exception&) {
      RethrowKeepingOutput(o.out.string());
    }
    std::cout << "wrote " << o.out.string() << ": " << manifest["frames"] << " frames, " << manifest["annotations"] << " objects, "
              << manifest["crops"] << " crops\n";
    return 0;
  });
}

int PerceiveCommand(int argc, char** argv, int first) {
  std::vector<OptionSpec> specs = {
      {"scene", "NAME|PATH", "shipped scene name, manifest .json or MJCF .xml", "desk_default"},
      {"objects", "A,B,...", "objects to place instead of the scene's default set", ""},
      {"seed", "N", "layout and depth-noise seed", "0"},
      {"lighting", "PRESET", "lighting preset (bright | dim)", ""},
      {"json", "", "print the detections as JSON (default: a table)", ""},
  };
  for (auto& s : PerceptionOptionSpecs()) specs.push_back(std::move(s));
  return RunCommand(specs, argc, argv, first, 0, {"hitf perceive [--scene S] [--objects LIST] [--seed N] [--lighting L] [--perception NAME] [--json]",
      "Builds the scene, takes one RGB-D frame of the desk camera and prints what the perception\n"
      "backend detects: label, class word, color/shape/material tags, position on the desk,\n"
      "image box and confidence; beside the ground truth of every object on the desk."},
      [&](const Args& args) -> int {
    const PerceptionArgs p = PerceptionArgsFrom(args);
    const auto manifest = sim::SceneManifest::Resolve(args.Require("scene"));
    const auto library = sim::ObjectLibrary::LoadDefault();
    sim::WorldOptions wo;
    wo.seed = uint64_t(args.Integer("seed", 0, std::numeric_limits<long long>::max()));
    if (auto l = args.Get("lighting")) wo.lighting = *l;
    if (args.Get("objects")) {
      for (const auto& n : args.List("objects")) wo.objects.push_back({n, std::nullopt, std::nullopt});
    }
    sim::World world = sim::World::Build(manifest, library, wo);
    perception::PerceptionSetup setup;
    setup.desk = manifest.desk;
    setup.models_dir = p.models_dir;
    setup.onnx = p.onnx;
    sim::Frame frame;
    cv::Mat clean_depth;
    if (perception::PerceptionNeedsGroundTruth(p.backend)) setup.truth = harness::OracleTruthOf(world, [&] { return perception::TruthFrame{frame.labels, clean_depth}; });
    auto backend = perception::MakePerception(p.backend, setup);
    auto renderer = sim::Renderer::Create(world, sim::GlBackendFromEnvironment());
    if (renderer->backend() == sim::GlBackend::kNone) throw std::runtime_error("perception needs a GL renderer; got " + renderer->description());
    frame = renderer->Render(world, "desk_rgbd", {true, true, true});
    clean_depth = frame.depth_m.clone();
    sim::DepthNoise(sim::DepthNoiseOptions{.enabled = p.depth_noise}, SubSeed(wo.seed, "perceive.depth_noise")).Apply(world, frame);
    const auto obs = backend->Observe({frame.camera, frame.sim_time_s, frame.rgb, frame.depth_m});

    nlohmann::json detections = nlohmann::json::array(), truth = nlohmann::json::array();
    auto footprint_json = [](const geometry::Footprint& f) -> nlohmann::json {
      return {{"center_xy_m", {f.center_xy_m.x(), f.center_xy_m.y()}}, {"half_extents_m", {f.half_extents_m.x(), f.half_extents_m.y()}},
              {"yaw_rad", f.yaw_rad}};
    };
    for (const auto& d : obs.detections) {
      detections.push_back({{"label", d.label}, {"class", d.class_name}, {"tags", d.tags}, {"tag_confidence", d.tag_confidence},
                            {"position_world_m", {d.position_world_m.x(), d.position_world_m.y(), d.position_world_m.z()}},
                            {"footprint", footprint_json(d.footprint)}, {"height_m", d.height_m}, {"bbox_px", d.bbox_px},
                            {"pixels", d.pixels}, {"confidence", d.confidence}});
    }
    for (const auto& [name, footprint] : world.FootprintsOnDesk()) {
      const auto& info = library.Get(name);
      truth.push_back({{"name", name}, {"class", harness::ObjectTruthOf(info).class_name},
                       {"tags", {{"color", info.color}, {"shape", info.shape}, {"material", info.material}}},
                       {"position_world_m", {footprint.center_xy_m.x(), footprint.center_xy_m.y(), manifest.desk.top_z_m}},
                       {"footprint", footprint_json(footprint)}});
    }
    const nlohmann::json out = {{"perception", p.backend}, {"scene", manifest.name}, {"seed", wo.seed}, {"lighting", world.lighting().name},
                                {"depth_noise", p.depth_noise}, {"elapsed_ms", obs.elapsed_ms}, {"detections", detections}, {"truth", truth}};
    if (args.Flag("json")) {
      std::cout << JsonText(out, 2) << "\n";
      return 0;
    }
    std::printf("%-34s %-16s %-8s %-12s %-9s %6s  %s\n", "label", "class", "color", "shape", "material", "conf", "position (x, y) m");
    for (const auto& d : obs.detections) {
      std::printf("%-34s %-16s %-8s %-12s %-9s %6.2f  (%.3f, %.3f)\n", d.label.c_str(), d.class_name.c_str(), d.tags.count("color") ? d.tags.at("color").c_str() : "",
                  d.tags.count("shape") ? d.tags.at("shape").c_str() : "", d.tags.count("material") ? d.tags.at("material").c_str() : "", d.confidence,
                  d.position_world_m.x(), d.position_world_m.y());
    }
    std::printf("%zu detections in %.1f ms (%s perception; %zu objects on the desk)\n", obs.detections.size(), obs.elapsed_ms, p.backend.c_str(), truth.size());
    return 0;
  });
}

int PerceptionEvalCommand(int argc, char** argv, int first) {
  std::vector<OptionSpec> specs = {
      {"frames", "N", "randomized desks per lighting", "100"},
      {"seed", "N", "the desks' seed (keep it away from the training seeds)", "1000003"},
      {"lighting", "LIST", "lighting presets, each on the same desks", "bright,dim"},
      {"out", "DIR", "the results folder (created, or replaced whole if it holds an earlier eval.json)", "out/perception-eval"},
  };
  for (auto& s : RandomDeskSpecs()) {
    if (s.name != "no-depth-noise") specs.push_back(std::move(s));
  }
  for (auto& s : PerceptionOptionSpecs()) specs.push_back(std::move(s));
  return RunCommand(specs, argc, argv, first, 0, {"hitf perception-eval [--frames N] [--lighting bright,dim] [--perception NAME] --out DIR",
      "The recognition study (the paper's Tables 1-2) on randomized desks never used in training:\n"
      "per-class precision and recall at the operating point, the precision-recall curve, the\n"
      "confusion matrix, attribute accuracy, position error and time per frame, per lighting.\n"
      "Writes eval.json, summary.md, pr_curve.csv, confusion_LIGHTING.csv and (with matplotlib)\n"
      "pr_curve.png and confusion_LIGHTING.png into --out."},
      [&](const Args& args) -> int {
    harness::PerceptionEvalOptions o;
    o.desk = RandomDeskFrom(args);
    const PerceptionArgs p = PerceptionArgsFrom(args);
    o.desk.depth_noise = p.depth_noise;
    o.perception = p.backend;
    o.perception_models = p.models_dir;
    o.onnx_files = p.onnx;
    o.frames = int(args.Integer("frames", 1, 100000));
    o.seed = uint64_t(args.Integer("seed", 0, std::numeric_limits<long long>::max()));
    o.lighting = args.List("lighting");
    o.out = args.Require("out");
    nlohmann::json eval;
    try {
      eval = harness::EvaluatePerception(o, Progress("hitf perception-eval"));
    } catch (const std::exception&) {
      RethrowKeepingOutput(o.out.string());
    }
    DrawPlots("perception", o.out, o.out);
    std::cout << harness::PerceptionEvalMarkdown(eval) << "\nresults: " << o.out.string() << "\n";
    return 0;
  });
}

}  // namespace hitf::app
