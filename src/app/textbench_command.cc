// hitf textbench: a reasoner on a text benchmark, per split and kind, beside majority and random.
#include <iostream>

#include "app/internal/args.h"
#include "app/internal/commands.h"
#include "app/internal/reasoner_args.h"
#include "common/common.h"
#include "harness/studies/text_benchmark.h"

namespace hitf::app {

int TextBenchCommand(int argc, char** argv, int first) {
  std::vector<OptionSpec> specs = {
      {"in", "FILE", "the benchmark, JSONL of {id, split, grouping, name_kind, expected, query} (default: the shipped "
                     "tests/data/placement_benchmark.jsonl)", ""},
      {"split", "NAME", "dev, test or all", "all"},
      {"config", "S1|S2|S3", "what the reasoner may see", "S3"},
      {"json", "", "print the scores as JSON (with every miss) instead of markdown tables", ""},
  };
  for (auto& s : ReasonerOptionSpecs()) specs.push_back(std::move(s));
  specs.push_back(MaxInputOption());
  return RunCommand(specs, argc, argv, first, 0, {"hitf textbench [--in FILE] [--split dev|test|all] [--backend NAME] [OPTIONS]",
      "Scores a reasoner on the text benchmark of placement queries (seen placements and an\n"
      "unseen object with the location the person would use), per split and kind of rule, with\n"
      "the majority baseline and random's expected accuracy beside it. Tune on dev; report test."},
      [&](const Args& args) -> int {
    const std::string split = args.Require("split");
    if (split != "dev" && split != "test" && split != "all") throw UsageError("--split must be dev, test or all");
    const auto path = args.Get("in") ? std::filesystem::path(*args.Get("in")) : DataRoot() / "tests" / "data" / "placement_benchmark.jsonl";
    std::vector<harness::TextBenchmarkCase> cases;
    for (auto& c : harness::ReadTextBenchmark(path, JsonLimitsFromArgs(args))) {
      if (split == "all" || c.split == split) cases.push_back(std::move(c));
    }
    if (cases.empty()) throw InputError(path.string(), "split", "no query in the " + split + " split");
    const auto config = reasoning::ParseAblationConfig(args.Require("config"));
    auto reasoner = reasoning::MakeReasoner(ReasonerOptionsFromArgs(args));
    const harness::TextBenchmarkScore score = harness::ScoreTextBenchmark(cases, *reasoner, config);
    if (args.Flag("json")) {
      nlohmann::json j = score.ToJson();
      j["benchmark"] = path.string();
      j["backend"] = std::string(reasoner->name());
      j["config"] = std::string(reasoning::AblationConfigName(config));
      std::cout << JsonText(j, 2) << "\n";
    } else {
      std::cout << "backend " << reasoner->name() << ", " << reasoning::AblationConfigName(config) << ", " << path.string() << "\n\n"
                << score.Markdown();
    }
    return 0;
  });
}

}  // namespace hitf::app
