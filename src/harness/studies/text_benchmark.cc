// The text benchmark: read the queries, ask a reasoner, score it beside majority and random.
#include <algorithm>
#include <iomanip>
#include <set>
#include <sstream>

#include "harness/studies/text_benchmark.h"

namespace hitf::harness {

std::vector<TextBenchmarkCase> ReadTextBenchmark(const std::filesystem::path& path, const JsonLimits& limits) {
  std::vector<TextBenchmarkCase> cases;
  std::set<std::string> ids;
  ForEachJsonLine(path, "the text benchmark", [&](const nlohmann::json& j, const std::string& where) {
    JsonReader r(j, where);
    if (!j.is_object()) r.Fail("", "each line must be an object {id, split, grouping, name_kind, expected, query}");
    r.RejectUnknownKeys({"id", "split", "grouping", "room", "rule", "name_kind", "expected", "query"});
    TextBenchmarkCase c;
    c.id = r.String("id");
    const size_t dot = c.id.find('.');
    if (dot == 0 || dot == std::string::npos || dot + 1 == c.id.size()) r.Fail("id", "must be <scenario>.<n>, e.g. \"a001.2\"");
    if (!ids.insert(c.id).second) r.Fail("id", "'" + c.id + "' appears twice");
    c.split = r.String("split");
    if (c.split != "dev" && c.split != "test") r.Fail("split", "must be dev or test");
    c.grouping = r.String("grouping");
    if (c.grouping.empty()) r.Fail("grouping", "must not be empty");
    c.name_kind = r.String("name_kind", "common");
    if (c.name_kind != "common" && c.name_kind != "multiword" && c.name_kind != "unfamiliar") {
      r.Fail("name_kind", "must be common, multiword or unfamiliar");
    }
    r.String("room", "");
    r.String("rule", "");
    c.expected = r.String("expected");
    if (!r.Has("query")) r.Fail("query", "missing (the hitf place query)");
    c.query = reasoning::PlacementQueryFromJson(r.Child("query").value(), where, "query");
    bool seen = false;
    for (const auto* list : {&c.query.history, &c.query.current_objects}) {
      for (const auto& o : *list) seen = seen || o.location == c.expected;
    }
    if (c.expected.empty() || !seen) r.Fail("expected", "'" + c.expected + "' is not where any object of the query is");
    if (!c.query.candidates.empty() &&
        std::find(c.query.candidates.begin(), c.query.candidates.end(), c.expected) == c.query.candidates.end()) {
      r.Fail("expected", "'" + c.expected + "' is not one of the query's candidates");
    }
    cases.push_back(std::move(c));
  }, limits);
  if (cases.empty()) throw InputError(path.string(), "", "the text benchmark holds no query");
  return cases;
}

TextBenchmarkScore ScoreTextBenchmark(const std::vector<TextBenchmarkCase>& cases, reasoning::Reasoner& reasoner,
                                      reasoning::AblationConfig config) {
  TextBenchmarkScore s;
  auto majority = reasoning::MakeMajorityReasoner();
  std::map<std::string, std::set<std::string>> scenarios;
  for (const auto& c : cases) {
    scenarios[c.split].insert(c.id.substr(0, c.id.find('.')));
    const auto d = reasoner.Decide(c.query, config);
    const bool right = d.ok() && d.location == c.expected;
    // random: uniform over where the config lets it choose (the candidates, else the located
    // objects it may see: the desk, and in S3 the history)
    std::set<std::string> locations(c.query.candidates.begin(), c.query.candidates.end());
    if (locations.empty()) {
      for (const auto& o : c.query.current_objects) {
        if (!o.location.empty()) locations.insert(o.location);
      }
      if (config == reasoning::AblationConfig::kS3) {
        for (const auto& o : c.query.history) locations.insert(o.location);
      }
    }
    const double by_majority = majority->Decide(c.query, config).location == c.expected;
    const double by_random = locations.count(c.expected) ? 1.0 / double(locations.size()) : 0.0;
    for (const std::string& row : {std::string("all"), c.grouping, "name: " + c.name_kind}) {
      auto& t = s.rows[c.split][row];
      ++t.n;
      t.right += right;
      t.majority_right += by_majority;
      t.random_right += by_random;
    }
    if (!right) {
      s.misses.push_back({{"id", c.id}, {"split", c.split}, {"object", c.query.new_object.name},
                          {"decided", d.ok() ? d.location : ""}, {"expected", c.expected},
                          {"rationale", d.ok() ? d.rationale : d.error}});
    }
  }
  for (const auto& [split, names] : scenarios) s.scenarios[split] = int(names.size());
  for (const auto& [split, rows] : s.rows) {
    double sum = 0;
    int kinds = 0;
    for (const auto& [row, t] : rows) {
      if (row == "all" || row.rfind("name: ", 0) == 0) continue;
      sum += 100.0 * t.right / t.n;
      ++kinds;
    }
    s.macro_pct[split] = kinds ? sum / kinds : 0;
  }
  return s;
}

nlohmann::json TextBenchmarkScore::ToJson() const {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [split, table] : rows) {
    nlohmann::json& js = j["splits"][split];
    js["scenarios"] = scenarios.at(split);
    js["macro_pct"] = macro_pct.at(split);
    for (const auto& [row, t] : table) {
      js["rows"][row] = {{"n", t.n}, {"right", t.right}, {"accuracy_pct", 100.0 * t.right / t.n},
                         {"majority_pct", 100.0 * t.majority_right / t.n}, {"random_pct", 100.0 * t.random_right / t.n}};
    }
  }
  j["misses"] = misses;
  return j;
}

std::string TextBenchmarkScore::Markdown() const {
  std::ostringstream md;
  md << std::fixed << std::setprecision(1);
  for (const auto& [split, table] : rows) {
    md << "| " << split << " (" << scenarios.at(split) << " scenarios) | n | policy | majority | random |\n|---|---|---|---|---|\n";
    for (const auto& [row, t] : table) {
      md << "| " << row << " | " << t.n << " | " << 100.0 * t.right / t.n << " % | " << 100.0 * t.majority_right / t.n << " % | "
         << 100.0 * t.random_right / t.n << " % |\n";
    }
    md << "| macro over the groupings | | " << macro_pct.at(split) << " % | | |\n\n";
  }
  return md.str();
}

}  // namespace hitf::harness
