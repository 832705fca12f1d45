// hitf compare: two results folders of one grid, policy against policy.
#include <iostream>

#include "common/output_folder.h"
#include "app/internal/args.h"
#include "app/internal/commands.h"
#include "app/internal/plots.h"
#include "harness/compare.h"
#include "sim/sim.h"

namespace hitf::app {

int CompareCommand(int argc, char** argv, int first) {
  std::vector<OptionSpec> specs = {
      {"out", "DIR", "also write compare.md, compare.json and plots/forest.png into DIR", ""},
      {"detect", "PTS", "the difference (points of satisfaction) whose detection to size in trials per user", "3"},
      {"alpha", "X", "the level of the two-sided test the sizing assumes", "0.05"},
      {"power", "X", "the power the sizing asks for", "0.8"},
      {"json", "", "print compare.json instead of the table", ""},
      {"no-plots", "", "with --out: do not draw the forest plot (by tools/plot/compare with matplotlib)", ""},
  };
  specs.push_back(MaxInputOption());
  return RunCommand(specs, argc, argv, first, 2, {"hitf compare A B [--out DIR] [--detect PTS] [--json]",
      "Compares results folder B with A (B - A), two runs of one grid (protocol, configs, users,\n"
      "episodes, seeds, lighting) with the same decision points: per config, user split and measure\n"
      "(the decision; the desk as left), the paired difference with its clustered 95 % CI (users, then\n"
      "trials, resampled), the independent CI beside it, a sign-flip permutation p-value over users,\n"
      "and the trials per user a difference of --detect points needs at 80 % power. Folders that are\n"
      "not comparable are refused with the reason (exit 2)."},
      [&](const Args& args) -> int {
    if (args.positional().size() != 2) throw UsageError("hitf compare needs two results folders (hitf compare A B)");
    harness::CompareOptions options;
    options.detect_pct = args.Number("detect", 0.01, 100);
    options.alpha = args.Number("alpha", 1e-6, 0.5);
    options.power = args.Number("power", 0.05, 0.999);
    options.limits = JsonLimitsFromArgs(args);
    const harness::Comparison c = harness::CompareResults(args.positional()[0], args.positional()[1], options);
    const nlohmann::json json = c.ToJson();
    const std::string md = c.Markdown();
    if (const auto out = args.Get("out")) {
      StagedFolder staged(*out, "compare");
      sim::WriteTextFile(staged.path() / "compare.json", JsonText(json, 2) + "\n");
      sim::WriteTextFile(staged.path() / "compare.md", md);
      staged.Commit();
      if (!args.Flag("no-plots")) DrawPlots("compare", std::filesystem::path(*out) / "compare.json", std::filesystem::path(*out) / "plots");
    }
    std::cout << (args.Flag("json") ? JsonText(json, 2) + "\n" : md);
    return 0;
  });
}

}  // namespace hitf::app
