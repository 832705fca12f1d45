// The placement reasoner: embedded decision latency over history sizes, the prompt and parse of
// the text backends, and the one-off cost of a fresh embedded reasoner (WordNet open + first
// lookups).
#include <benchmark/benchmark.h>

#include "common/common.h"
#include "reasoning/reasoning.h"

namespace hitf::reasoning {
namespace {

// the shipped object library as the reasoner sees it: name, category, color, material
std::vector<ObjectView> LibraryObjects() {
  const auto path = DataRoot() / "scenes" / "objects" / "library.json";
  const auto json = ReadJsonFile(path);
  std::vector<ObjectView> objects;
  for (const auto& o : json.at("objects")) {
    objects.push_back({o.at("name"), {{"category", o.at("category")}, {"color", o.at("color")}, {"material", o.at("material")}}, ""});
  }
  return objects;
}

// `history_items` sightings: snapshots of 10 library objects at regions that follow their
// category (a user who groups by kind), `unique` = every sighting a different object name
PlacementQuery QueryWithHistory(int history_items, bool unique) {
  static const std::vector<ObjectView> library = LibraryObjects();
  PlacementQuery q;
  for (int i = 0; i < history_items; ++i) {
    ObjectView o = library[size_t(i) % (library.size() - 1)];
    o.location = std::string(1, "ABCDEFGHI"[std::hash<std::string>{}(o.tags.at("category")) % 9]);
    if (unique) o.name += " " + std::to_string(i);
    q.history.push_back(o);
  }
  for (int i = 0; i < 8; ++i) {
    ObjectView o = library[size_t(i * 5) % (library.size() - 1)];
    o.location = std::string(1, "ABCDEFGHI"[std::hash<std::string>{}(o.tags.at("category")) % 9]);
    q.current_objects.push_back(o);
  }
  q.new_object = library.back();  // never in the history
  return q;
}

void BM_Embedded_Decide(benchmark::State& state) {
  auto reasoner = MakeReasoner({});
  const auto query = QueryWithHistory(int(state.range(0)), state.range(1) != 0);
  reasoner->Decide(query, AblationConfig::kS3);  // warm: WordNet lookups are cached per reasoner
  for (auto _ : state) benchmark::DoNotOptimize(reasoner->Decide(query, AblationConfig::kS3));
  state.SetItemsProcessed(state.iterations());
  state.counters["history_items"] = double(state.range(0));
}
BENCHMARK(BM_Embedded_Decide)->ArgNames({"history", "unique"})
    ->Args({10, 0})->Args({100, 0})->Args({1000, 0})->Args({1000, 1})->Unit(benchmark::kMicrosecond);

void BM_Prompt_BuildAndParse(benchmark::State& state) {
  const auto tmpl = PromptTemplate::LoadDefault();
  const auto query = QueryWithHistory(100, false);
  std::vector<std::string> names;
  for (const auto& a : Anchors(query)) names.push_back(a.name);
  const std::string answer = "**1. Analysis:** groups by kind\n**2. Recommendation:** place next to " + names[3] +
                             ".\n**3. Rationale:** same category";
  for (auto _ : state) {
    benchmark::DoNotOptimize(BuildPrompt(tmpl, query, AblationConfig::kS3));
    benchmark::DoNotOptimize(ParseAnswer(answer, names));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Prompt_BuildAndParse)->Unit(benchmark::kMicrosecond);

// a fresh reasoner and its first decision on 20 objects: the vocabulary, WordNet's open and the
// first lookups of every name (libwordnet opens its files once per process; the OS caches them)
void BM_Embedded_FreshReasonerFirstDecision(benchmark::State& state) {
  const auto query = QueryWithHistory(20, false);
  for (auto _ : state) {
    auto reasoner = MakeReasoner({});
    benchmark::DoNotOptimize(reasoner->Decide(query, AblationConfig::kS3));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Embedded_FreshReasonerFirstDecision)->Unit(benchmark::kMillisecond);


// ---------------------------------------------------------------------------------------------
// Structured policies. The same answer ({"location": "A"}) through a C++ callable (hitf's side:
// the visible query as JSON and the answer's checks, no transport) and through the exec pipe to a
// policy that answers without parsing (bench/constant_policy.cc): the difference is what the pipe
// costs per decision. The pipe to the C++ nearest-neighbour example (tools/policies) adds its JSON
// parse and its search.

nlohmann::json ConstantAnswer(const nlohmann::json&) { return {{"location", "A"}}; }

void BM_Policy_Callable(benchmark::State& state) {
  auto reasoner = MakeCallableReasoner("callable", ConstantAnswer);
  const auto query = QueryWithHistory(int(state.range(0)), false);
  for (auto _ : state) benchmark::DoNotOptimize(reasoner->Decide(query, AblationConfig::kS3));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Policy_Callable)->ArgName("history")->Arg(10)->Arg(100)->Unit(benchmark::kMicrosecond);

void ExecPipe(benchmark::State& state, const char* command) {
  ReasonerOptions o;
  o.backend = "exec";
  o.policy.command = command;
  auto reasoner = MakeReasoner(o);
  const auto query = QueryWithHistory(int(state.range(0)), false);
  reasoner->Decide(query, AblationConfig::kS3);  // warm
  int fallbacks = 0;
  for (auto _ : state) {
    const auto d = reasoner->Decide(query, AblationConfig::kS3);
    fallbacks += d.fallback;
    benchmark::DoNotOptimize(d);
  }
  if (fallbacks) state.SkipWithError("the policy fell back");
  state.SetItemsProcessed(state.iterations());
}
void BM_Policy_ExecPipe_Constant(benchmark::State& state) { ExecPipe(state, HITF_CONSTANT_POLICY); }
BENCHMARK(BM_Policy_ExecPipe_Constant)->ArgName("history")->Arg(10)->Arg(100)->UseRealTime()->Unit(benchmark::kMicrosecond);
void BM_Policy_ExecPipe_NearestNeighbourCpp(benchmark::State& state) { ExecPipe(state, HITF_NN_POLICY); }
BENCHMARK(BM_Policy_ExecPipe_NearestNeighbourCpp)->ArgName("history")->Arg(10)->Arg(100)->UseRealTime()->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace hitf::reasoning
