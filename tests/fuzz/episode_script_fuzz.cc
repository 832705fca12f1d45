// An episode script (scenes/episodes/*.json), checked against the shipped users and library.
#include "harness/users.h"
#include "harness/scripts.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hitf;
  static const auto users = harness::LoadUsers(DataRoot() / "scenes" / "users");
  static const auto library = sim::ObjectLibrary::LoadDefault();
  const auto path = fuzz::ScratchFile(fuzz::AsText(data, size), ".json");
  fuzz::Expect([&] { (void)harness::EpisodeScript::FromJsonFile(path, users, library); });
  return 0;
}
