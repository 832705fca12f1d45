// hitf render | objects | scenes
#include <chrono>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>

#include "common/output_folder.h"
#include "app/internal/args.h"
#include "app/internal/commands.h"
#include "sim/sim.h"

namespace hitf::app {
namespace {

uint64_t ParseSeed(const Args& args) { return uint64_t(args.Integer("seed", 0, std::numeric_limits<long long>::max())); }

// renders as the options say into `out`, whole or not at all
int RenderInto(const Args& args, const std::string& out) {
  const sim::GlBackend gl =
      args.Get("gl") ? sim::ParseGlBackend(*args.Get("gl")) : sim::GlBackendFromEnvironment(sim::GlBackend::kAuto);
  if (gl == sim::GlBackend::kNone) throw UsageError("--gl none renders no images; choose auto, egl or osmesa");

  const sim::SceneManifest manifest = sim::SceneManifest::Resolve(args.Require("scene"));
  const sim::ObjectLibrary library = sim::ObjectLibrary::LoadDefault();
  sim::WorldOptions options;
  options.seed = ParseSeed(args);
  if (auto l = args.Get("lighting")) options.lighting = *l;
  if (args.Get("objects")) {
    for (const auto& n : args.List("objects")) options.objects.push_back({n, std::nullopt, std::nullopt});
  }
  options.user_present = !args.Flag("no-user");
  const std::string camera = args.Require("camera");

  sim::World world = sim::World::Build(manifest, library, options);  // checks objects and lighting
  world.Camera(camera);  // checks the camera name before a GL context is opened
  // every file lands in a staging folder first: a failure anywhere leaves `out` as it was
  StagedFolder staged(out, "render");
  auto renderer = sim::Renderer::Create(world, gl);
  if (renderer->backend() == sim::GlBackend::kNone) {
    throw std::runtime_error("no GL backend could start: " + renderer->description());
  }
  std::cerr << "hitf render: gl backend " << renderer->description() << "\n";
  const auto t0 = std::chrono::steady_clock::now();
  sim::Frame frame = renderer->Render(world, camera, {true, true, true});
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  sim::WriteFrameFiles(frame, world.SegmentationLabels(), staged.path());

  nlohmann::json info;
  info["tool_version"] = ToolVersion();
  info["git_revision"] = GitRevision();
  info["mujoco_version"] = sim::MujocoVersion();
  info["gl_backend"] = sim::GlBackendName(renderer->backend());
  info["gl_description"] = renderer->description();
  info["scene"] = manifest.ToJson();
  info["camera"] = camera;
  info["seed"] = options.seed;
  info["lighting"] = world.lighting().name;
  info["user_present"] = world.user_present();
  info["render_ms"] = ms;
  info["sim_time_s"] = world.time_s();
  for (const auto& s : world.ObjectStates()) {
    info["objects"].push_back({{"name", s.name},
                               {"position_world_m", {s.position_world_m.x(), s.position_world_m.y(), s.position_world_m.z()}},
                               {"yaw_rad", s.yaw_rad},
                               {"region", s.region ? std::string(1, *s.region) : std::string()},
                               {"on_desk", s.on_desk},
                               {"upright", s.upright}});
  }
  sim::WriteTextFile(staged.path() / "render.json", JsonText(info, 2) + "\n");
  staged.Commit();
  std::cout << "wrote " << out << "/{rgb.png,depth.png,depth.npy,seg.png,seg.json,camera.json,render.json}"
            << " (" << camera << ", " << frame.camera.intrinsics.width << "x" << frame.camera.intrinsics.height << ", "
            << world.lighting().name << ", seed " << options.seed << ")\n";
  return 0;
}

}  // namespace

int RenderCommand(int argc, char** argv, int first) {
  const std::vector<OptionSpec> specs = {
      {"scene", "NAME|PATH", "shipped scene name, manifest .json or MJCF .xml", "desk_default"},
      {"camera", "NAME", "desk_rgbd | face | overview (the scene's cameras)", "desk_rgbd"},
      {"lighting", "PRESET", "lighting preset (bright | dim)", ""},
      {"seed", "N", "layout seed for objects without a fixed pose", "0"},
      {"objects", "A,B,...", "objects to place instead of the scene's default set", ""},
      {"no-user", "", "render with the seat empty", ""},
      {"gl", "BACKEND", "auto | egl | osmesa (or $HITF_GL)", ""},
      {"out", "DIR", "output folder (created, or replaced whole if it holds an earlier render.json)", ""},
  };
  return RunCommand(specs, argc, argv, first, 0, {"hitf render [--scene NAME|PATH] [--camera NAME] [--lighting bright|dim] [--seed N] --out DIR",
      "Builds the scene, lets it settle and writes rgb.png, depth.png (uint16 mm), depth.npy\n"
      "(float32 m), seg.png, seg.json (label id -> name), camera.json (K, T_world_cam) and\n"
      "render.json (versions, GL backend, ground truth) into DIR."},
      [&](const Args& args) -> int {
    const std::string out = args.Require("out");
    try {
      return RenderInto(args, out);
    } catch (const std::exception&) {
      RethrowKeepingOutput(out);
    }
  });
}

int ObjectsCommand(int argc, char** argv, int first) {
  const std::vector<OptionSpec> specs = {{"json", "", "machine-readable output", ""}};
  return RunCommand(specs, argc, argv, first, 0, {"hitf objects [--json]",
      "Lists the object library (scenes/objects/library.json)."},
      [&](const Args& args) -> int {
    const sim::ObjectLibrary library = sim::ObjectLibrary::LoadDefault();
    if (args.Flag("json")) {
      nlohmann::json out = nlohmann::json::array();
      for (const auto& o : library.objects()) {
        out.push_back({{"name", o.name},
                       {"category", o.category},
                       {"color", o.color},
                       {"accent_color", o.accent_color},
                       {"shape", o.shape},
                       {"material", o.material},
                       {"function", o.function},
                       {"size_m", o.size_m},
                       {"mass_kg", o.mass_kg},
                       {"parts", o.parts.size()}});
      }
      std::cout << JsonText(out, 2) << "\n";
      return 0;
    }
    std::cout << std::left << std::setw(28) << "name" << std::setw(14) << "category" << std::setw(8) << "color"
              << std::setw(13) << "shape" << std::setw(9) << "material" << std::setw(14) << "function"
              << "size cm (x y z)    mass g\n";
    for (const auto& o : library.objects()) {
      std::ostringstream size;
      size << std::fixed << std::setprecision(1) << o.size_m[0] * 100 << " " << o.size_m[1] * 100 << " " << o.size_m[2] * 100;
      std::cout << std::left << std::setw(28) << o.name << std::setw(14) << o.category << std::setw(8) << o.color
                << std::setw(13) << o.shape << std::setw(9) << o.material << std::setw(14) << o.function << std::setw(19)
                << size.str() << int(std::lround(o.mass_kg * 1000)) << "\n";
    }
    std::cout << library.objects().size() << " objects\n";
    return 0;
  });
}

int ScenesCommand(int argc, char** argv, int first) {
  const std::vector<OptionSpec> specs = {{"json", "", "machine-readable output", ""}};
  return RunCommand(specs, argc, argv, first, 0, {"hitf scenes [--json]",
      "Lists the shipped scenes (scenes/*.json)."},
      [&](const Args& args) -> int {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& name : sim::SceneManifest::ShippedSceneNames()) {
      const auto m = sim::SceneManifest::FromJsonFile(DataRoot() / "scenes" / (name + ".json"));
      nlohmann::json j = m.ToJson();
      j["description"] = m.description;
      out.push_back(j);
      if (!args.Flag("json")) {
        std::cout << m.name << ": " << m.description << "\n  cameras: " << JoinNames(KeysOf(m.camera_sizes))
                  << "; lighting: " << JoinNames(KeysOf(m.lighting_presets))
                  << "; default objects: " << m.objects.size() << "\n";
      }
    }
    if (args.Flag("json")) std::cout << JsonText(out, 2) << "\n";
    return 0;
  });
}

}  // namespace hitf::app
