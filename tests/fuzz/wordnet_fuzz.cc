// The WordNet files libwordnet would read (index.noun, data.noun, noun.exc): the check that stands
// before it. The first byte picks the file the rest is taken for.
#include "reasoning/internal/wordnet_files.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hitf;
  if (size == 0) return 0;
  static const char* const kFiles[] = {"index.noun", "data.noun", "noun.exc", "index.verb", "data.verb", "verb.exc"};
  const std::string file = kFiles[data[0] % 6];
  const std::string text(fuzz::AsText(data + 1, size - 1));
  fuzz::Expect([&] { reasoning::internal::CheckWordNetText(file, text); });
  return 0;
}
