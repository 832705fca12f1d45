// An LLM's answer text (the three-line contract), parsed against a desk's object names.
#include "reasoning/reasoning.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hitf;
  static const std::vector<std::string> desk = {"mug_green_ceramic", "pen_blue_plastic", "book_red_paper", "cup",
                                                "cup 2", "coffee table", "storage box"};
  fuzz::Expect([&] { (void)reasoning::ParseAnswer(fuzz::AsText(data, size), desk); });
  return 0;
}
