// The reasoner backends behind the factory (reasoner_factory.cc). Private to src/reasoning.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "reasoning/internal/lexicon.h"
#include "reasoning/reasoning.h"

namespace hitf::reasoning::internal {

/// Tags as "key=value, key=value" ("(none)" when empty), as the prompt shows them.
std::string TagsText(const std::map<std::string, std::string>& tags);

/// The embedded reasoner over a WordNet lexicon, with the modifier vocabulary read from
/// assets/vocab (InputError naming the file if malformed).
std::unique_ptr<Reasoner> MakeEmbeddedReasoner(std::shared_ptr<Lexicon> lexicon);

/// Where a text backend gets its answer for a prompt: the reply, or an error ("llm timeout: ...").
struct SourcedAnswer {
  std::optional<std::string> text;
  std::string error;
  bool cache_hit = false;
};
using AnswerSource = std::function<SourcedAnswer(const std::string& prompt)>;

/// A reasoner that builds the paper's prompt, gets the answer from `source`, parses it against
/// the anchors and resolves the location; when that fails and `fallback` is set, `fallback`
/// decides and the decision records the failure.
std::unique_ptr<Reasoner> MakeTextReasoner(std::string name, PromptTemplate prompt_template, AnswerSource source,
                                           std::unique_ptr<Reasoner> fallback);

/// Turns `decision` (of backend `name`, which failed for `failure`) into the fallback's decision
/// for the same query, recording the failure; without a fallback it becomes an error decision.
/// The one fallback rule of every backend that can fail.
void FallBack(PlacementDecision& decision, Reasoner* fallback, const std::string& name, const std::string& failure,
              const PlacementQuery& query, AblationConfig config);

/// A structured policy's reply to one query: its answer object, or why there is none
/// ("timeout: ...", "exited: ...", "malformed: ...").
struct PolicyReply {
  std::optional<nlohmann::json> answer;
  std::string failure;
};
/// A policy that takes the query JSON (the `hitf place` query, as the config sees it, with an
/// "id") and gives its answer JSON. Never throws.
using JsonPolicy = std::function<PolicyReply(const nlohmann::json& query)>;

/// A reasoner over a structured policy (exec, a Python callable): sends the visible query, checks
/// the answer ({"location", "next_to", "analysis", "rationale"} or {"error"}: the location one of
/// the candidates, next_to one of the anchors, the id echoed if given) and falls back on anything
/// else, recording why.
std::unique_ptr<Reasoner> MakeJsonPolicyReasoner(std::string name, JsonPolicy policy, std::unique_ptr<Reasoner> fallback);

}  // namespace hitf::reasoning::internal
