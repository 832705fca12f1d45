// Perception on one desk frame (rendering excluded): the embedded backend (segmentation, crops and
// the CNN through OpenCV DNN) and the oracle, on the default desk's ten objects with depth noise.
#include <benchmark/benchmark.h>

#include "harness/episode.h"
#include "perception/internal/desk_vision.h"
#include "perception/perception.h"
#include "sim/sim.h"

namespace hitf::perception {
namespace {

struct DeskShot {
  sim::World world;
  sim::Frame frame;
  cv::Mat clean_depth;
};

// the default desk's frame, rendered once; nullptr without a GL renderer
std::unique_ptr<DeskShot> Shot() {
  static const sim::SceneManifest manifest = sim::SceneManifest::Resolve("desk_default");
  static const sim::ObjectLibrary library = sim::ObjectLibrary::LoadDefault();
  auto shot = std::make_unique<DeskShot>(DeskShot{sim::World::Build(manifest, library), {}, {}});
  auto renderer = sim::Renderer::Create(shot->world, sim::GlBackendFromEnvironment());
  if (renderer->backend() == sim::GlBackend::kNone) return nullptr;
  shot->frame = renderer->Render(shot->world, "desk_rgbd", {true, true, true});
  shot->clean_depth = shot->frame.depth_m.clone();
  sim::DepthNoise({}, 1).Apply(shot->world, shot->frame);
  return shot;
}

void ObserveBench(benchmark::State& state, const std::string& backend) {
  auto shot = Shot();
  if (!shot) {
    state.SkipWithError("no GL renderer");
    return;
  }
  PerceptionSetup setup;
  setup.desk = shot->world.manifest().desk;
  if (backend == "oracle") setup.truth = harness::OracleTruthOf(shot->world, [&] { return TruthFrame{shot->frame.labels, shot->clean_depth}; });
  auto perception = MakePerception(backend, setup);
  const RgbdFrame frame{shot->frame.camera, shot->frame.sim_time_s, shot->frame.rgb, shot->frame.depth_m};
  perception->Observe(frame);  // warm-up (OpenCV DNN allocates on the first forward)
  size_t detections = 0;
  for (auto _ : state) detections = perception->Observe(frame).detections.size();
  state.SetItemsProcessed(state.iterations());
  state.counters["detections"] = double(detections);
}

void BM_Perception_Embedded_DeskDefault(benchmark::State& state) { ObserveBench(state, "embedded"); }
BENCHMARK(BM_Perception_Embedded_DeskDefault)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// the embedded backend's geometric half alone: height above the desk and segmentation
void BM_Perception_EmbeddedSegmentation_DeskDefault(benchmark::State& state) {
  auto shot = Shot();
  if (!shot) {
    state.SkipWithError("no GL renderer");
    return;
  }
  const RgbdFrame frame{shot->frame.camera, shot->frame.sim_time_s, shot->frame.rgb, shot->frame.depth_m};
  const auto& desk = shot->world.manifest().desk;
  size_t segments = 0;
  for (auto _ : state) {
    const cv::Mat height = internal::HeightAboveDesk(frame, desk);
    segments = internal::SegmentDesk(frame, desk, height).size();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["segments"] = double(segments);
}
BENCHMARK(BM_Perception_EmbeddedSegmentation_DeskDefault)->Unit(benchmark::kMillisecond)->MinTime(1.0);

void BM_Perception_Oracle_DeskDefault(benchmark::State& state) { ObserveBench(state, "oracle"); }
BENCHMARK(BM_Perception_Oracle_DeskDefault)->Unit(benchmark::kMillisecond)->MinTime(1.0);

}  // namespace
}  // namespace hitf::perception
