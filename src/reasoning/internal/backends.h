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

}  // namespace hitf::reasoning::internal
