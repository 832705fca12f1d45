// A replay file (--replay FILE): JSONL of recorded prompts and answers.
#include "reasoning/reasoning.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hitf;
  const auto path = fuzz::ScratchFile(fuzz::AsText(data, size), ".jsonl");
  fuzz::Expect([&] { (void)reasoning::ReadReplayFile(path); });
  return 0;
}
