// A scene manifest (scenes/*.json): desk, regions, cameras, lighting presets.
#include "sim/sim.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hitf;
  const auto path = fuzz::ScratchFile(fuzz::AsText(data, size), ".json");
  fuzz::Expect([&] { (void)sim::SceneManifest::FromJsonFile(path); });
  return 0;
}
