// A JSONL stream of queries, read line by line under small caps as hitf place --jsonl reads it:
// every line is answered or refused on its own.
#include <sstream>

#include "reasoning/reasoning.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hitf;
  JsonLimits limits;
  limits.max_line_bytes = 2048;  // small, so the too-long path is reached too
  limits.max_depth = 16;
  std::istringstream in{std::string(fuzz::AsText(data, size))};
  std::string line;
  bool too_long = false;
  for (int number = 1; ReadLineBounded(in, line, limits.max_line_bytes, too_long); ++number) {
    const std::string where = "stdin:" + std::to_string(number);
    fuzz::Expect([&] {
      if (too_long) throw LineTooLongError(where, limits);
      (void)reasoning::PlacementQueryFromJson(ParseJsonLine(line, where, limits), where);
    });
  }
  return 0;
}
