// What every backend shares: the ablation view of a query, the query and decision JSON, the
// anchors a recommendation may name, the options, and the factory table.
#include <algorithm>
#include <fstream>
#include <unordered_map>

#include "reasoning/internal/backends.h"
#include "reasoning/reasoning.h"

namespace hitf::reasoning {
namespace {

ObjectView ObjectFromJson(const JsonReader& r, const char* name_key, bool needs_location) {
  r.RejectUnknownKeys({name_key, "tags", "location"});
  ObjectView o;
  o.name = r.String(name_key);
  if (o.name.empty()) r.Fail(name_key, "must not be empty");
  if (r.Has("tags")) {
    const auto tags = r.Child("tags");
    if (!tags.value().is_object()) r.Fail("tags", "must be an object of attribute -> value strings");
    for (const auto& [k, v] : tags.value().items()) {
      if (!v.is_string()) tags.Fail(k, "must be a string");
      o.tags[k] = v.get<std::string>();
    }
  }
  o.location = needs_location ? r.String("location") : r.String("location", "");
  if (needs_location && o.location.empty()) r.Fail("location", "must not be empty");
  return o;
}

nlohmann::json ObjectToJson(const ObjectView& o, const char* name_key) {
  nlohmann::json j = {{name_key, o.name}};
  if (!o.tags.empty()) j["tags"] = o.tags;
  if (!o.location.empty()) j["location"] = o.location;
  return j;
}

std::vector<ObjectView> ObjectList(const JsonReader& r, const char* key, const char* name_key, bool needs_location) {
  std::vector<ObjectView> out;
  if (!r.Has(key)) return out;
  const auto list = r.Child(key);
  if (!list.value().is_array()) r.Fail(key, "must be an array");
  for (size_t i = 0; i < list.value().size(); ++i) out.push_back(ObjectFromJson(list.Element(i), name_key, needs_location));
  return out;
}

}  // namespace

PlacementQuery PlacementQueryFromJson(const nlohmann::json& json, const std::string& file, const std::string& where) {
  JsonReader r(json, file, where);
  if (!json.is_object()) r.Fail("", "a query must be a JSON object");
  r.RejectUnknownKeys({"id", "user_id", "history", "history_summary", "current_objects", "candidates", "query"});
  PlacementQuery q;
  q.user_id = r.String("user_id", "");
  q.history = ObjectList(r, "history", "object", true);
  q.history_summary = r.String("history_summary", "");
  q.current_objects = ObjectList(r, "current_objects", "name", false);
  if (r.Has("candidates")) {
    const auto list = r.Child("candidates");
    if (!list.value().is_array()) r.Fail("candidates", "must be an array of location strings");
    for (size_t i = 0; i < list.value().size(); ++i) {
      if (!list.value()[i].is_string() || list.value()[i].get<std::string>().empty()) {
        r.Fail("candidates[" + std::to_string(i) + "]", "must be a non-empty string");
      }
      q.candidates.push_back(list.value()[i].get<std::string>());
    }
  }
  if (!r.Has("query")) r.Fail("query", "missing (the object to place: {\"name\": ..., \"tags\": {...}})");
  q.new_object = ObjectFromJson(r.Child("query"), "name", false);
  return q;
}

nlohmann::json PlacementQueryToJson(const PlacementQuery& q) {
  nlohmann::json j = nlohmann::json::object();
  if (!q.user_id.empty()) j["user_id"] = q.user_id;
  j["history"] = nlohmann::json::array();
  for (const auto& h : q.history) j["history"].push_back(ObjectToJson(h, "object"));
  if (!q.history_summary.empty()) j["history_summary"] = q.history_summary;
  j["current_objects"] = nlohmann::json::array();
  for (const auto& c : q.current_objects) j["current_objects"].push_back(ObjectToJson(c, "name"));
  if (!q.candidates.empty()) j["candidates"] = q.candidates;
  j["query"] = ObjectToJson(q.new_object, "name");
  return j;
}

std::vector<ObjectView> Anchors(const PlacementQuery& query) {
  std::vector<ObjectView> anchors;
  for (const auto& c : query.current_objects) {
    if (!c.location.empty()) anchors.push_back(c);
  }
  if (!anchors.empty()) return anchors;
  // the history's objects at their most frequent location (ties: the latest)
  for (auto& s : SummarizeHistory(query.history)) anchors.push_back(std::move(s.object));
  return anchors;
}

std::vector<HistoryObject> SummarizeHistory(const std::vector<ObjectView>& history, TagFilter keep_tag) {
  struct Where {
    std::map<std::string, std::pair<int, size_t>> at;  // location -> (count, last index)
  };
  std::unordered_map<std::string, size_t> index;
  std::vector<HistoryObject> out;
  std::vector<Where> where;
  std::string key;
  for (size_t i = 0; i < history.size(); ++i) {
    const auto& h = history[i];
    if (h.location.empty()) continue;
    key = h.name;
    for (const auto& [k, v] : h.tags) {
      if (!keep_tag || keep_tag(k)) key.append("\x1f").append(k).append("=").append(v);
    }
    auto [it, inserted] = index.emplace(key, out.size());
    if (inserted) {
      out.emplace_back();
      where.emplace_back();
    }
    HistoryObject& s = out[it->second];
    s.last_index = i;
    ++s.sightings;
    auto& w = where[it->second].at[h.location];
    ++w.first;
    w.second = i;
  }
  for (size_t a = 0; a < out.size(); ++a) {
    // the latest sighting's name and tags (copied once, not per sighting)
    const ObjectView& latest = history[out[a].last_index];
    out[a].object.name = latest.name;
    for (const auto& [k, v] : latest.tags) {
      if (!keep_tag || keep_tag(k)) out[a].object.tags.emplace(k, v);
    }
    std::pair<int, size_t> best{-1, 0};
    for (const auto& [location, cw] : where[a].at) {
      if (cw > best) best = cw, out[a].object.location = location;
    }
    out[a].modal_count = best.first;
  }
  return out;
}

nlohmann::json PlacementDecisionToJson(const PlacementDecision& d) {
  nlohmann::json j;
  if (d.ok()) {
    j["location"] = d.location;
    j["next_to"] = d.next_to;
    j["analysis"] = d.analysis;
    j["rationale"] = d.rationale;
  } else {
    j["error"] = d.error;
  }
  j["backend"] = d.backend;
  j["fallback"] = d.fallback;
  if (d.fallback) j["fallback_reason"] = d.fallback_reason;
  if (d.cache_hit) j["cache_hit"] = true;
  j["latency_ms"] = d.latency_ms;
  return j;
}

ReasonerOptions ReasonerOptions::FromJson(const nlohmann::json& json, const std::string& file) {
  JsonReader r(json, file);
  if (!json.is_object()) r.Fail("", "the reasoner config must be a JSON object");
  r.RejectUnknownKeys({"backend", "llm", "llm_cache", "cache_mode", "replay_file", "prompt_template", "policy", "fallback_to_embedded"});
  ReasonerOptions o;
  o.backend = r.String("backend", o.backend);
  const auto names = ReasonerBackendNames();
  if (std::find(names.begin(), names.end(), o.backend) == names.end()) {
    r.Fail("backend", "unknown reasoner backend '" + o.backend + "' (valid: " + JoinNames(names) + ")");
  }
  o.llm_cache = r.String("llm_cache", "");
  if (r.Has("cache_mode")) {
    try {
      o.cache_mode = memory::ParseCacheMode(r.String("cache_mode"));
    } catch (const InputError& e) {
      r.Fail("cache_mode", e.reason());
    }
  }
  o.replay_file = r.String("replay_file", "");
  o.prompt_template = r.String("prompt_template", "");
  o.fallback_to_embedded = r.Bool("fallback_to_embedded", o.fallback_to_embedded);
  if (r.Has("policy")) {
    const auto p = r.Child("policy");
    p.RejectUnknownKeys({"command", "timeout_s", "startup_timeout_s", "max_restarts", "max_answer_bytes"});
    auto& c = o.policy;
    c.command = p.String("command", c.command);
    c.timeout_s = p.Number("timeout_s", c.timeout_s);
    if (!(c.timeout_s >= 0.001 && c.timeout_s <= 3600)) p.Fail("timeout_s", "must lie in [0.001, 3600] seconds");
    c.startup_timeout_s = p.Number("startup_timeout_s", c.startup_timeout_s);
    if (!(c.startup_timeout_s >= 0.001 && c.startup_timeout_s <= 3600)) p.Fail("startup_timeout_s", "must lie in [0.001, 3600] seconds");
    const int64_t restarts = p.Integer("max_restarts", c.max_restarts);
    if (restarts < 0 || restarts > 1000) p.Fail("max_restarts", "must lie in [0, 1000]");
    c.max_restarts = int(restarts);
    const int64_t bytes = p.Integer("max_answer_bytes", int64_t(c.max_answer_bytes));
    if (bytes < 1024 || bytes > (int64_t(1) << 30)) p.Fail("max_answer_bytes", "must lie in [1024, 2^30]");
    c.max_answer_bytes = size_t(bytes);
  }
  if (r.Has("llm")) {
    const auto l = r.Child("llm");
    l.RejectUnknownKeys({"base_url", "model", "temperature", "max_tokens", "connect_timeout_s", "request_timeout_s",
                         "total_budget_s", "max_attempts", "backoff_initial_s", "backoff_max_s", "max_response_bytes"});
    auto& c = o.llm;
    c.base_url = l.String("base_url", c.base_url);
    c.model = l.String("model", c.model);
    c.temperature = l.Number("temperature", c.temperature);
    auto integer = [&](const char* key, int64_t fallback, int64_t lo, int64_t hi) {
      const int64_t v = l.Integer(key, fallback);
      if (v < lo || v > hi) l.Fail(key, "must lie in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
      return v;
    };
    auto seconds = [&](const char* key, double fallback, double lo, double hi) {
      const double v = l.Number(key, fallback);
      if (!(v >= lo && v <= hi)) l.Fail(key, "must lie in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] seconds");
      return v;
    };
    c.max_tokens = int(integer("max_tokens", c.max_tokens, 1, 1 << 20));
    c.max_attempts = int(integer("max_attempts", c.max_attempts, 1, 100));
    c.max_response_bytes = size_t(integer("max_response_bytes", int64_t(c.max_response_bytes), 1024, int64_t(1) << 30));
    c.connect_timeout_s = seconds("connect_timeout_s", c.connect_timeout_s, 0.01, 3600);
    c.request_timeout_s = seconds("request_timeout_s", c.request_timeout_s, 0.01, 3600);
    c.total_budget_s = seconds("total_budget_s", c.total_budget_s, 0.01, 86400);
    c.backoff_initial_s = seconds("backoff_initial_s", c.backoff_initial_s, 0, 3600);
    c.backoff_max_s = seconds("backoff_max_s", c.backoff_max_s, 0, 3600);
    if (!(c.temperature >= 0 && c.temperature <= 2)) l.Fail("temperature", "must lie in [0, 2]");
  }
  return o;
}

nlohmann::json ReasonerOptions::ToJson() const {
  return {{"backend", backend},
          {"llm",
           {{"base_url", llm.base_url}, {"model", llm.model}, {"temperature", llm.temperature}, {"max_tokens", llm.max_tokens},
            {"connect_timeout_s", llm.connect_timeout_s}, {"request_timeout_s", llm.request_timeout_s},
            {"total_budget_s", llm.total_budget_s}, {"max_attempts", llm.max_attempts},
            {"backoff_initial_s", llm.backoff_initial_s}, {"backoff_max_s", llm.backoff_max_s},
            {"max_response_bytes", llm.max_response_bytes}}},
          {"llm_cache", llm_cache.string()},
          {"cache_mode", memory::CacheModeName(cache_mode)},
          {"replay_file", replay_file.string()},
          {"prompt_template", prompt_template.string()},
          {"policy",
           {{"command", policy.command}, {"timeout_s", policy.timeout_s}, {"startup_timeout_s", policy.startup_timeout_s},
            {"max_restarts", policy.max_restarts}, {"max_answer_bytes", policy.max_answer_bytes}}},
          {"fallback_to_embedded", fallback_to_embedded}};
}

std::vector<RecordedAnswer> ReadReplayFile(const std::filesystem::path& path, const JsonLimits& limits) {
  std::vector<RecordedAnswer> answers;
  ForEachJsonLine(path, "replay file", [&](const nlohmann::json& j, const std::string& where) {
    JsonReader r(j, where);
    if (!j.is_object()) r.Fail("", "each line must be an object {\"prompt\": ..., \"answer\": ...}");
    r.RejectUnknownKeys({"prompt", "answer"});
    answers.push_back({r.String("prompt"), r.String("answer")});
  }, limits);
  return answers;
}

std::string ReplayLine(const std::string& prompt, const std::string& answer) {
  return JsonText(nlohmann::json{{"prompt", prompt}, {"answer", answer}});
}

}  // namespace hitf::reasoning
