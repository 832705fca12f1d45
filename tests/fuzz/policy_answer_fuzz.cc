// A structured policy's answer line (the exec backend and Python callables), checked against a
// query's anchors and candidates: any JSON a policy prints is a decision or a recorded failure.
#include "reasoning/reasoning.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hitf;
  static reasoning::PlacementQuery query = [] {
    reasoning::PlacementQuery q;
    q.current_objects = {{"mug", {{"color", "red"}}, "B"}, {"mug", {}, "C"}, {"cup 2", {}, "A"}};
    q.history = {{"banana", {{"color", "yellow"}}, "C"}};
    q.candidates = {"A", "B", "C"};
    q.new_object = {"lemon", {{"color", "yellow"}}, ""};
    return q;
  }();
  nlohmann::json answer;
  try {
    answer = ParseJsonText(fuzz::AsText(data, size));
  } catch (const JsonParseFailure&) {
    return 0;  // the exec backend treats a line that is not JSON as a failed answer before this
  }
  auto reasoner = reasoning::MakeCallableReasoner("fuzz", [&](const nlohmann::json&) { return answer; }, false);
  // never throws; a decision is either a candidate location or an error
  const auto d = reasoner->Decide(query, reasoning::AblationConfig::kS3);
  if (d.ok() && d.location != "A" && d.location != "B" && d.location != "C") __builtin_trap();
  return 0;
}
