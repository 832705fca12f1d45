// The text backends (openai, replay): the paper's prompt out, the three-line answer back, parsed
// against the anchors; failures fall back to the embedded reasoner and are recorded.
#include <algorithm>
#include <chrono>
#include <unordered_map>

#include "reasoning/internal/backends.h"

namespace hitf::reasoning {

std::string HistorySummaryText(const std::vector<ObjectView>& history, const HistoryTextLimits& limits) {
  auto order = SummarizeHistory(history);
  std::sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.last_index > b.last_index; });  // latest first
  std::string text;
  size_t shown = 0;
  for (const auto& s : order) {
    std::string line = "- " + s.object.name;
    if (!s.object.tags.empty()) line += " (" + internal::TagsText(s.object.tags) + ")";
    line += ": usually at " + s.object.location + " (" + std::to_string(s.modal_count) + " of " + std::to_string(s.sightings) + " times)\n";
    if (shown >= limits.max_objects || text.size() + line.size() > limits.max_chars) break;
    text += line;
    ++shown;
  }
  if (shown < order.size()) text += "(" + std::to_string(order.size() - shown) + " more objects omitted)\n";
  return text;
}

std::string BuildPrompt(const PromptTemplate& prompt_template, const PlacementQuery& q, AblationConfig config) {
  std::string history;
  if (config == AblationConfig::kS3) history = q.history_summary.empty() ? HistorySummaryText(q.history) : q.history_summary;
  return prompt_template.Build(config, history, Anchors(q), q.new_object);
}

namespace internal {

void FallBack(PlacementDecision& d, Reasoner* fallback, const std::string& name, const std::string& failure,
              const PlacementQuery& query, AblationConfig config) {
  if (!fallback) {
    d.location.clear();
    d.error = name + ": " + failure;
    return;
  }
  PlacementDecision f = fallback->Decide(query, config);
  f.fallback = true;
  f.fallback_reason = name + ": " + failure;
  f.prompt = d.prompt;
  f.cache_hit = d.cache_hit;
  d = std::move(f);
}

namespace {

class TextReasoner : public Reasoner {
 public:
  TextReasoner(std::string name, PromptTemplate prompt_template, AnswerSource source, std::unique_ptr<Reasoner> fallback)
      : name_(std::move(name)), template_(std::move(prompt_template)), source_(std::move(source)), fallback_(std::move(fallback)) {}
  std::string_view name() const override { return name_; }

  PlacementDecision Decide(const PlacementQuery& query, AblationConfig config) override {
    const auto start = std::chrono::steady_clock::now();
    const PlacementQuery visible = VisibleQuery(query, config);
    const auto anchors = Anchors(visible);
    PlacementDecision d;
    d.backend = name_;
    std::string failure;
    if (anchors.empty()) {
      failure = "no evidence: nothing on the desk or in the visible history to place next to";
    } else {
      d.prompt = BuildPrompt(template_, visible, config);
      const SourcedAnswer answer = source_(d.prompt);
      d.cache_hit = answer.cache_hit;
      if (!answer.text) {
        failure = answer.error;
      } else {
        d.answer_text = *answer.text;
        std::vector<std::string> names;
        for (const auto& a : anchors) names.push_back(a.name);
        const ParseResult parsed = ParseAnswer(*answer.text, names);
        if (!parsed.ok()) {
          failure = "answer: " + std::string(ParseErrorKindName(parsed.error.kind)) + ": " + parsed.error.detail;
        } else {
          // the anchor of that name (several of one name: the first at an allowed location)
          auto allowed_at = [&](const ObjectView& a) {
            return visible.candidates.empty() ||
                   std::find(visible.candidates.begin(), visible.candidates.end(), a.location) != visible.candidates.end();
          };
          auto anchor = std::find_if(anchors.begin(), anchors.end(),
                                     [&](const ObjectView& a) { return a.name == parsed.answer->next_to && allowed_at(a); });
          const bool allowed = anchor != anchors.end();
          if (!allowed) anchor = std::find_if(anchors.begin(), anchors.end(), [&](const ObjectView& a) { return a.name == parsed.answer->next_to; });
          if (anchor == anchors.end()) {
            failure = "answer: " + parsed.answer->next_to + " is not among the anchors";
          } else if (!allowed) {
            failure = "answer: " + anchor->name + " is at " + anchor->location + ", which is not one of the candidates";
          } else {
            d.next_to = anchor->name;
            d.location = anchor->location;
            d.analysis = parsed.answer->analysis;
            d.rationale = parsed.answer->rationale;
          }
        }
      }
    }
    if (!failure.empty()) FallBack(d, fallback_.get(), name_, failure, query, config);
    d.latency_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return d;
  }

 private:
  std::string name_;
  PromptTemplate template_;
  AnswerSource source_;
  std::unique_ptr<Reasoner> fallback_;
};

}  // namespace

std::unique_ptr<Reasoner> MakeTextReasoner(std::string name, PromptTemplate prompt_template, AnswerSource source,
                                           std::unique_ptr<Reasoner> fallback) {
  return std::make_unique<TextReasoner>(std::move(name), std::move(prompt_template), std::move(source), std::move(fallback));
}

}  // namespace internal
}  // namespace hitf::reasoning
