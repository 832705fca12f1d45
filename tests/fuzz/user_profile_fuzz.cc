// A simulated user's profile file (scenes/users/*.json).
#include "harness/users.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hitf;
  const auto path = fuzz::ScratchFile(fuzz::AsText(data, size), ".json");
  fuzz::Expect([&] { (void)harness::UserProfile::FromJsonFile(path); });
  return 0;
}
