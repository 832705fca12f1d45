// Physics and offscreen rendering of the default desk scene.
#include <benchmark/benchmark.h>

#include "sim/sim.h"

namespace hitf::sim {
namespace {

World DefaultWorld() {
  static const SceneManifest manifest = SceneManifest::Resolve("desk_default");
  static const ObjectLibrary library = ObjectLibrary::LoadDefault();
  return World::Build(manifest, library);
}

// mj_step on the default scene (arm holding its pose, ten objects resting): steps per second and
// the real-time factor (simulated seconds per wall-clock second)
void BM_MjStep_DeskDefault(benchmark::State& state) {
  World world = DefaultWorld();
  world.Step(100);  // warm-up
  for (auto _ : state) world.Step(1);
  state.SetItemsProcessed(state.iterations());
  state.counters["real_time_factor"] =
      benchmark::Counter(double(state.iterations()) * world.timestep_s(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MjStep_DeskDefault)->MinTime(1.0);

void BM_WorldBuild_DeskDefault(benchmark::State& state) {
  static const SceneManifest manifest = SceneManifest::Resolve("desk_default");
  static const ObjectLibrary library = ObjectLibrary::LoadDefault();
  WorldOptions opt;
  opt.settle_s = 0;
  for (auto _ : state) benchmark::DoNotOptimize(World::Build(manifest, library, opt));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_WorldBuild_DeskDefault)->Unit(benchmark::kMillisecond);

// one 640x480 desk_rgbd frame per iteration with the requested parts; frames per second
void RenderBench(benchmark::State& state, RenderRequest request) {
  World world = DefaultWorld();
  std::unique_ptr<Renderer> renderer;
  try {
    renderer = Renderer::Create(world, GlBackendFromEnvironment(GlBackend::kAuto));
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  if (renderer->backend() == GlBackend::kNone) {
    state.SkipWithError(("no GL backend: " + renderer->description()).c_str());
    return;
  }
  state.SetLabel(renderer->description());
  for (int i = 0; i < 5; ++i) renderer->Render(world, "desk_rgbd", request);  // warm-up
  for (auto _ : state) {
    world.Step(1);  // a changing scene, as in an episode
    benchmark::DoNotOptimize(renderer->Render(world, "desk_rgbd", request));
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["fps"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Render_RgbDepth(benchmark::State& state) { RenderBench(state, {true, true, false}); }
void BM_Render_Segmentation(benchmark::State& state) { RenderBench(state, {false, false, true}); }
void BM_Render_RgbDepthSegmentation(benchmark::State& state) { RenderBench(state, {true, true, true}); }
BENCHMARK(BM_Render_RgbDepth)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
BENCHMARK(BM_Render_Segmentation)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
BENCHMARK(BM_Render_RgbDepthSegmentation)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();

// a new episode's first desk frame: a new world, then its renderer made afresh (a new GL context,
// every shader compiled again) or rebound from the last episode's (Renderer::Rebind)
void FirstFrameBench(benchmark::State& state, bool rebind) {
  std::unique_ptr<Renderer> renderer;
  for (auto _ : state) {
    World world = DefaultWorld();
    try {
      renderer = rebind && renderer ? Renderer::Rebind(std::move(renderer), world)
                                    : Renderer::Create(world, GlBackendFromEnvironment(GlBackend::kAuto));
    } catch (const std::exception& e) {
      state.SkipWithError(e.what());
      return;
    }
    benchmark::DoNotOptimize(renderer->Render(world, "desk_rgbd", {true, true, true}));
    if (!rebind) renderer.reset();
  }
  state.SetItemsProcessed(state.iterations());
}
void BM_FirstFrame_NewContext(benchmark::State& state) { FirstFrameBench(state, false); }
void BM_FirstFrame_Rebind(benchmark::State& state) { FirstFrameBench(state, true); }
BENCHMARK(BM_FirstFrame_NewContext)->Unit(benchmark::kMillisecond)->MinTime(3.0)->UseRealTime();
BENCHMARK(BM_FirstFrame_Rebind)->Unit(benchmark::kMillisecond)->MinTime(3.0)->UseRealTime();

}  // namespace
}  // namespace hitf::sim
