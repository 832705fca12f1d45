// An MJCF scene file as hitf reads it before MuJoCo does: the files it names (<include>, assets,
// under meshdir / texturedir / assetdir), each checked to be a regular file under the cap.
#include "sim/internal/mjcf_files.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hitf;
  const auto path = fuzz::ScratchFile(fuzz::AsText(data, size), ".xml");
  fuzz::Expect([&] { sim::internal::CheckReferencedFiles(path, fuzz::AsText(data, size)); });
  return 0;
}
