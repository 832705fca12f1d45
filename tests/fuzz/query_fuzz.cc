// A `hitf place` query (one JSON document): parsed, then decided by the embedded reasoner and
// turned into a prompt and an answer, as hitf place does.
#include "reasoning/reasoning.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hitf;
  static const auto reasoner = reasoning::MakeReasoner({});
  static const auto prompt_template = reasoning::PromptTemplate::LoadDefault();
  fuzz::Expect([&] {
    const auto query = reasoning::PlacementQueryFromJson(ParseJsonText(fuzz::AsText(data, size)), "query.json");
    for (auto config : {reasoning::AblationConfig::kS1, reasoning::AblationConfig::kS3}) {
      const auto decision = reasoner->Decide(query, config);
      (void)JsonText(reasoning::PlacementDecisionToJson(decision));
      (void)reasoning::BuildPrompt(prompt_template, reasoning::VisibleQuery(query, config), config);
    }
  });
  return 0;
}
