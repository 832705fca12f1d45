// Merging the results folders of one grid's shards into the folder the unsharded run writes.
#include <algorithm>
#include <map>
#include <set>
#include <stdexcept>

#include "common/output_folder.h"
#include "common/stage_clock.h"
#include "harness/experiment.h"
#include "harness/internal/results_folder.h"
#include "harness/internal/run_record.h"
#include "harness/report.h"
#include "sim/sim.h"

namespace hitf::harness {
namespace {

namespace fs = std::filesystem;

using Part = internal::ResultsFolder;

Part ReadPart(const fs::path& f, const fs::path& out, std::set<std::string>& seen, const JsonLimits& limits) {
  if (IsInside(out, f) || IsInside(f, out)) {
    throw InputError(f.string(), "", "and --out " + out.string() + " lie inside one another; the merged folder replaces --out whole");
  }
  if (!seen.insert(fs::weakly_canonical(f).string()).second) throw InputError(f.string(), "", "is named twice");
  return internal::ReadResultsFolder(f, limits);
}

// one grid: the same tables' inputs, the same options (but the folder) and the same code
void CheckOneGrid(const std::vector<Part>& parts) {
  auto options_of = [](nlohmann::json config) {
    config.erase("out");
    return config;
  };
  const Part& first = parts.front();
  for (const auto& p : parts) {
    const std::string file = (p.dir / "run.json").string();
    if (p.run["summary_inputs"] != first.run["summary_inputs"]) {
      throw InputError(file, "summary_inputs", "differs from " + first.dir.string() + "'s: the folders are not shards of one grid");
    }
    if (options_of(p.run.value("config", nlohmann::json())) != options_of(first.run.value("config", nlohmann::json()))) {
      throw InputError(file, "config", "the runs were made with other options than " + first.dir.string() + "'s");
    }
    if (p.run.value("git_revision", "") != first.run.value("git_revision", "")) {
      throw InputError(file, "git_revision", "made by other code (" + p.run.value("git_revision", "") + ") than " + first.dir.string() + " (" +
                                                 first.run.value("git_revision", "") + ")");
    }
  }
}

// every run once, in grid order, with its rows
struct Held {
  size_t part;
  nlohmann::json entry;
  std::vector<DecisionRow> rows;
};

std::map<size_t, Held> RunsByIndex(std::vector<Part>& parts, size_t grid_runs) {
  std::map<size_t, Held> by_index;
  for (size_t k = 0; k < parts.size(); ++k) {
    const std::string file = (parts[k].dir / "run.json").string(), decisions = (parts[k].dir / "decisions.jsonl").string();
    size_t next_row = 0;
    for (const auto& entry : parts[k].run["runs"]) {
      const size_t index = entry["index"].get<size_t>();
      const size_t n = entry.value("decisions", size_t(0));
      if (index >= grid_runs) throw InputError(file, "runs[].index", std::to_string(index) + " lies outside the grid");
      if (next_row + n > parts[k].rows.size()) throw InputError(decisions, "", "holds fewer decisions than run.json counts");
      if (auto it = by_index.find(index); it != by_index.end()) {
        throw InputError(file, "runs", "run " + std::to_string(index) + " (" + entry.value("config", "") + " " + entry.value("episode", "") +
                                           ") is also in " + parts[it->second.part].dir.string());
      }
      auto& rows = parts[k].rows;
      by_index.emplace(index, Held{k, entry, {rows.begin() + long(next_row), rows.begin() + long(next_row + n)}});
      next_row += n;
    }
    if (next_row != parts[k].rows.size()) throw InputError(decisions, "", "holds more decisions than run.json counts");
  }
  return by_index;
}

// the stores, pictures, videos and policy logs beside the results (the logs named by their shard)
void CopyBeside(const std::vector<Part>& parts, const fs::path& out) {
  for (size_t k = 0; k < parts.size(); ++k) {
    const Part& p = parts[k];
    for (const char* sub : {"stores", "pictures", "videos"}) CopyWithoutLinks(p.dir / sub, out / sub);
    std::error_code ec;
    if (!fs::is_directory(fs::symlink_status(p.dir / "policy", ec))) continue;
    const std::string shard = p.run.value("shard", "1/1");
    std::string tag = shard == "merged" ? "part-" + std::to_string(k + 1) : "shard-" + shard;
    std::replace(tag.begin(), tag.end(), '/', '-');
    fs::create_directories(out / "policy");
    for (const auto& log : fs::directory_iterator(p.dir / "policy")) {
      CopyWithoutLinks(log.path(), out / "policy" / (log.path().stem().stem().string() + "." + tag + ".stderr.log"));
    }
  }
}

// the merged run.json: the first part's, with every run, the calibrations, the span of time and
// where each part came from
nlohmann::json MergedRun(const std::vector<Part>& parts, nlohmann::json runs, const fs::path& out, double& wall_s) {
  nlohmann::json shards = nlohmann::json::array(), calibration = nlohmann::json::object();
  std::string started, finished;
  double longest = 0;
  for (const auto& p : parts) {
    const nlohmann::json fits = p.run.value("calibration", nlohmann::json::object());  // alive while iterated
    for (const auto& [scene, c] : fits.items()) calibration[scene] = c;
    longest = std::max(longest, p.run.value("wall_s", 0.0));
    const std::string s = p.run.value("started", ""), f = p.run.value("finished", "");
    if (started.empty() || s < started) started = s;
    if (f > finished) finished = f;
    shards.push_back({{"folder", p.dir.string()}, {"shard", p.run.value("shard", "1/1")}, {"runs", p.run["runs"].size()},
                      {"host", p.run.value("host", "")}, {"wall_s", p.run.value("wall_s", 0.0)}});
  }
  if (wall_s < 0) wall_s = longest;  // by default the longest shard's: shards run side by side
  nlohmann::json run = parts.front().run;
  run["runs"] = std::move(runs);
  run["calibration"] = calibration;
  run["started"] = started;
  run["finished"] = finished;
  run["wall_s"] = wall_s;
  run["shard"] = "merged";
  run["merged_from"] = shards;
  run["config"]["out"] = out.string();
  return run;
}

}  // namespace

namespace {

// run.json's fields that merge, compare and the summary read, each of the type they read it as:
// a tampered file is an input error naming the field, never a library exception
void CheckRunRecord(const nlohmann::json& run, const std::string& file) {
  const JsonReader r(run, file);
  if (!run.is_object()) r.Fail("", "expected an object");
  for (const char* key : {"git_revision", "shard", "started", "finished", "host"}) r.String(key, "");
  r.Number("wall_s", 0.0);
  for (const char* key : {"config", "calibration", "summary_inputs"}) {
    if (r.Has(key) && !run[key].is_object()) r.Fail(key, "expected an object");
  }
  if (!run["runs"].is_array()) r.Fail("runs", "expected an array");
  for (size_t i = 0; i < run["runs"].size(); ++i) {
    const JsonReader e = r.Child("runs").Element(i);
    if (!e.value().is_object()) e.Fail("", "expected an object");
    auto count = [&](const char* key, bool required) {
      if (!e.Has(key)) {
        if (required) e.Fail(key, "missing: made by an older hitf");
        return;
      }
      const nlohmann::json& v = e.value()[key];
      if (!v.is_number_integer() || v.get<int64_t>() < 0 || v.get<int64_t>() > (int64_t(1) << 40)) {
        e.Fail(key, "expected a count (an integer from 0 to 2^40)");
      }
    };
    count("index", true);
    for (const char* key : {"decisions", "phantom_decisions", "extra_decisions", "face_frames", "stranger_writes"}) count(key, false);
    e.String("config");
    for (const char* key : {"episode", "lighting"}) e.String(key, "");
    e.Integer("seed", 0);
    e.Number("wall_s", 0.0);
    if (e.Has("identity_windows")) {
      const JsonReader w = e.Child("identity_windows");
      if (!w.value().is_object()) w.Fail("", "expected an object");
      for (const auto& [key, value] : w.value().items()) {
        if (!value.is_number_integer() || value.get<int64_t>() < 0) w.Fail(key, "expected a count");
      }
    }
    if (e.Has("stages_s")) {
      try {
        StageClock::FromJson(e.value()["stages_s"]);
      } catch (const std::invalid_argument& bad) {
        e.Fail("stages_s", bad.what());
      }
    }
  }
}

}  // namespace

internal::ResultsFolder internal::ReadResultsFolder(const fs::path& f, const JsonLimits& limits) {
  if (!fs::is_directory(f)) throw InputError(f.string(), "", "not a folder");
  const fs::path run_file = f / "run.json";
  if (!fs::exists(run_file)) throw InputError(f.string(), "run.json", "missing: not a results folder of hitf ablation");
  ResultsFolder p{f, ReadJsonFile(run_file, limits), {}};
  if (!p.run.is_object() || !p.run.contains("summary_inputs") || !p.run.contains("runs")) {
    throw InputError(run_file.string(), "summary_inputs", "missing: made by an older hitf, or not by hitf ablation");
  }
  CheckRunRecord(p.run, run_file.string());
  if (!fs::exists(f / "decisions.jsonl")) throw InputError(f.string(), "decisions.jsonl", "missing: the folder holds no decision rows");
  ForEachJsonLine(f / "decisions.jsonl", "decisions file", [&](const nlohmann::json& j, const std::string& where) {
    p.rows.push_back(DecisionRow::FromJson(j, where));
  }, limits);
  return p;
}

Summary MergeAblation(const std::vector<fs::path>& folders, const fs::path& out_path, const MergeOptions& options) {
  if (folders.empty()) throw InputError("hitf merge", "", "no folders to merge");
  std::vector<Part> parts;
  std::set<std::string> seen;
  for (const auto& f : folders) parts.push_back(ReadPart(f, out_path, seen, options.limits));
  CheckOneGrid(parts);
  const SummaryInputs inputs = SummaryInputs::FromJson(parts.front().run["summary_inputs"], (parts.front().dir / "run.json").string());
  std::vector<DecisionRow> rows;
  nlohmann::json runs = nlohmann::json::array();
  for (auto& [index, h] : RunsByIndex(parts, inputs.grid_runs)) {
    runs.push_back(h.entry);
    rows.insert(rows.end(), std::make_move_iterator(h.rows.begin()), std::make_move_iterator(h.rows.end()));
  }
  StagedFolder staged(out_path, "ablation");
  CopyBeside(parts, staged.path());
  double wall_s = options.wall_s.value_or(-1);
  const nlohmann::json run = MergedRun(parts, runs, out_path, wall_s);
  Summary summary = Summarize(inputs, rows, runs, sim::ObjectLibrary::LoadDefault());
  summary.wall_s = wall_s;
  summary.shards = int(parts.size());
  WriteResultsFolder(staged, run, rows, summary);
  return summary;
}

}  // namespace hitf::harness
