// Identification of one face-camera frame (rendering excluded): the embedded backend's detector,
// embedder and matching against a gallery of 20 or 60 people (the argument) with 10 templates each,
// and the vote.
#include <benchmark/benchmark.h>

#include <random>

#include "harness/faces.h"
#include "identity/identity.h"
#include "sim/sim.h"

namespace hitf::identity {
namespace {

void BM_Identity_Embedded_Frame(benchmark::State& state) {
  static const sim::SceneManifest manifest = sim::SceneManifest::Resolve("desk_default");
  static const sim::ObjectLibrary library = sim::ObjectLibrary::LoadDefault();
  sim::World world = sim::World::Build(manifest, library);
  auto renderer = sim::Renderer::Create(world, sim::GlBackendFromEnvironment());
  if (renderer->backend() == sim::GlBackend::kNone) {
    state.SkipWithError("no GL renderer");
    return;
  }
  auto identifier = MakeIdentifier("embedded");
  Gallery gallery;
  for (const auto& s : harness::SyntheticIdentities("dev", int(state.range(0)))) {
    gallery[s.user_id] = harness::EnrollmentEmbeddings(world, *renderer, *identifier, s.face, 10, 1);
  }
  identifier->SetGallery(gallery);
  // a few probe frames of one person under varied conditions, rendered once
  const auto person = harness::SyntheticIdentities("dev", 1).front();
  world.SetFaceAppearance(person.face);
  std::mt19937_64 rng(9);
  std::vector<FaceFrame> frames;
  for (int i = 0; i < 8; ++i) {
    world.SetFaceConditions(sim::SampleFaceConditions(rng));
    frames.push_back(harness::FaceFrameOf(world, *renderer));
  }
  identifier->Observe(frames.front());  // warm-up (OpenCV DNN allocates on the first forward)
  size_t i = 0, confirmed = 0;
  for (auto _ : state) confirmed += identifier->Observe(frames[i++ % frames.size()]).value_or("") == person.user_id;
  state.SetItemsProcessed(state.iterations());
  state.counters["confirmed_share"] = double(confirmed) / double(state.iterations());
}
BENCHMARK(BM_Identity_Embedded_Frame)->Arg(20)->Arg(60)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_Identity_Vote(benchmark::State& state) {
  TemporalVote vote;
  FrameIdentity a, b;
  a.user = "alice", a.confidence = 0.8;
  b.user = "bob", b.confidence = 0.8;
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(vote.Push(++i % 3 ? a : b));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Identity_Vote);

}  // namespace
}  // namespace hitf::identity
