// A results folder's run.json as hitf merge and hitf compare read it (a shard from another
// machine): every field they use, of the type they use it as.
#include <fstream>

#include "harness/internal/results_folder.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hitf;
  const auto folder = fuzz::ScratchFile("", ".unused").parent_path() / "results";
  std::filesystem::create_directories(folder);
  std::ofstream(folder / "run.json", std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), std::streamsize(size));
  std::ofstream(folder / "decisions.jsonl", std::ios::trunc);
  fuzz::Expect([&] { (void)harness::internal::ReadResultsFolder(folder); });
  return 0;
}
