// A reasoner config (--reasoner-config FILE), and the LLM URL check it leads to.
#include "reasoning/llm_client.h"
#include "reasoning/reasoning.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hitf;
  fuzz::Expect([&] {
    const auto options = reasoning::ReasonerOptions::FromJson(ParseJsonText(fuzz::AsText(data, size)), "reasoner.json");
    (void)JsonText(options.ToJson());
    reasoning::CheckLlmBaseUrl(options.llm.base_url);
  });
  return 0;
}
