// Structured policies (exec, a Python callable): the visible query out as JSON, the answer JSON
// back, checked against the anchors and the candidates; anything unusable falls back and is recorded.
#include <algorithm>
#include <chrono>

#include "reasoning/internal/backends.h"

namespace hitf::reasoning {
namespace internal {
namespace {

/// The keys of a `hitf place` answer a policy may send (the output-only ones are accepted and
/// ignored, so a policy may forward an answer of `hitf place` itself).
bool IsAnswerKey(const std::string& key) {
  static const char* const kKeys[] = {"id", "location", "next_to", "analysis", "rationale", "error",
                                      "backend", "fallback", "fallback_reason", "cache_hit", "latency_ms", "line"};
  return std::any_of(std::begin(kKeys), std::end(kKeys), [&](const char* k) { return key == k; });
}

// a policy's text as it may be shown: no terminal escapes, and at most `max` bytes
std::string Shortened(const std::string& text, size_t max = 200) {
  const std::string safe = WithoutControls(text);
  return safe.size() <= max ? safe : safe.substr(0, max) + "...";
}

/// Fills `d` from `answer`, or returns why it cannot be used.
std::string ReadAnswer(const nlohmann::json& answer, int64_t id, const PlacementQuery& visible,
                       const std::vector<ObjectView>& anchors, PlacementDecision& d) {
  if (!answer.is_object()) return "malformed: the answer must be a JSON object, got " + Shortened(JsonText(answer));
  for (const auto& [key, value] : answer.items()) {
    if (!IsAnswerKey(key)) return "malformed: unknown key '" + Shortened(key, 60) + "' (an answer has location, next_to, analysis, rationale or error)";
  }
  if (answer.contains("id") && answer["id"] != nlohmann::json(id)) {
    return "malformed: the answer is for query " + Shortened(JsonText(answer["id"]), 60) + ", not for query " + std::to_string(id);
  }
  auto text = [&](const char* key, std::string& out) -> std::string {
    if (!answer.contains(key)) return "";
    if (!answer[key].is_string()) return std::string("malformed: ") + key + " must be a string";
    out = WithoutControls(answer[key].get<std::string>());  // shown in reports and on terminals
    return "";
  };
  std::string declined, location, next_to;
  for (auto [key, out] : {std::pair<const char*, std::string*>{"error", &declined}, {"location", &location},
                          {"next_to", &next_to}, {"analysis", &d.analysis}, {"rationale", &d.rationale}}) {
    if (auto failure = text(key, *out); !failure.empty()) return failure;
  }
  if (answer.contains("error")) return "declined: " + Shortened(declined);
  if (!next_to.empty()) {
    // the anchor of that name; of several, the one at the answer's location
    auto named = [&](const ObjectView& a) { return a.name == next_to; };
    auto anchor = std::find_if(anchors.begin(), anchors.end(), [&](const ObjectView& a) { return named(a) && (location.empty() || a.location == location); });
    if (anchor == anchors.end()) anchor = std::find_if(anchors.begin(), anchors.end(), named);
    if (anchor == anchors.end()) {
      std::vector<std::string> names;
      for (const auto& a : anchors) names.push_back(a.name);
      return "malformed: next_to '" + Shortened(next_to, 60) + "' is not one of the objects to place next to (" + Shortened(JoinNames(names)) + ")";
    }
    if (location.empty()) location = anchor->location;
  }
  if (location.empty()) return "malformed: the answer names no location (and no next_to)";
  if (!visible.candidates.empty() && std::find(visible.candidates.begin(), visible.candidates.end(), location) == visible.candidates.end()) {
    return "malformed: location '" + Shortened(location, 60) + "' is not one of the candidates (" + JoinNames(visible.candidates) + ")";
  }
  d.location = location;
  d.next_to = next_to;
  return "";
}

class JsonPolicyReasoner : public Reasoner {
 public:
  JsonPolicyReasoner(std::string name, JsonPolicy policy, std::unique_ptr<Reasoner> fallback)
      : name_(std::move(name)), policy_(std::move(policy)), fallback_(std::move(fallback)) {}
  std::string_view name() const override { return name_; }

  PlacementDecision Decide(const PlacementQuery& query, AblationConfig config) override {
    const auto start = std::chrono::steady_clock::now();
    const PlacementQuery visible = VisibleQuery(query, config);
    const auto anchors = Anchors(visible);
    nlohmann::json json = PlacementQueryToJson(visible);
    json["id"] = ++last_id_;
    const PolicyReply reply = policy_(json);
    PlacementDecision d;
    d.backend = name_;
    std::string failure = reply.failure;
    if (reply.answer) {
      d.answer_text = JsonText(*reply.answer);
      failure = ReadAnswer(*reply.answer, last_id_, visible, anchors, d);
    } else if (failure.empty()) {
      failure = "no answer";
    }
    if (!failure.empty()) FallBack(d, fallback_.get(), name_, failure, query, config);
    d.latency_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return d;
  }

 private:
  std::string name_;
  JsonPolicy policy_;
  std::unique_ptr<Reasoner> fallback_;
  int64_t last_id_ = 0;
};

}  // namespace

std::unique_ptr<Reasoner> MakeJsonPolicyReasoner(std::string name, JsonPolicy policy, std::unique_ptr<Reasoner> fallback) {
  return std::make_unique<JsonPolicyReasoner>(std::move(name), std::move(policy), std::move(fallback));
}

}  // namespace internal

std::unique_ptr<Reasoner> MakeCallableReasoner(std::string name, std::function<nlohmann::json(const nlohmann::json& query)> policy,
                                               bool fallback_to_embedded) {
  internal::JsonPolicy call = [policy = std::move(policy)](const nlohmann::json& query) {
    internal::PolicyReply reply;
    try {
      reply.answer = policy(query);
    } catch (const std::exception& e) {
      reply.failure = std::string("raised: ") + OneLine(e.what());
    }
    return reply;
  };
  auto fallback = fallback_to_embedded ? internal::MakeEmbeddedReasoner(internal::Lexicon::Open()) : nullptr;
  return internal::MakeJsonPolicyReasoner(std::move(name), std::move(call), std::move(fallback));
}

}  // namespace hitf::reasoning
