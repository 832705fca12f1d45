// The one table of reasoner backends (default first).
#include <iostream>
#include <memory>
#include <unordered_map>

#include "reasoning/internal/backends.h"
#include "common/factory_table.h"
#include "reasoning/internal/policy_process.h"
#include "reasoning/llm_client.h"

namespace hitf::reasoning {
namespace {

PromptTemplate TemplateOf(const ReasonerOptions& o) {
  return o.prompt_template.empty() ? PromptTemplate::LoadDefault() : PromptTemplate::Load(o.prompt_template);
}

std::unique_ptr<Reasoner> FallbackOf(const ReasonerOptions& o) {
  return o.fallback_to_embedded ? internal::MakeEmbeddedReasoner(internal::Lexicon::Open()) : nullptr;
}

std::unique_ptr<Reasoner> MakeEmbedded(const ReasonerOptions&) { return internal::MakeEmbeddedReasoner(internal::Lexicon::Open()); }

std::unique_ptr<Reasoner> MakeOpenAi(const ReasonerOptions& o) {
  auto client = std::make_shared<OpenAiClient>(o.llm, ApiKeyFromEnvironment());
  std::shared_ptr<memory::ResponseCache> cache;
  if (!o.llm_cache.empty() && o.cache_mode != memory::CacheMode::kOff) {
    cache = std::make_shared<memory::ResponseCache>(memory::ResponseCache::Open(o.llm_cache, o.cache_mode));
  }
  const std::string parameters = nlohmann::json{{"temperature", o.llm.temperature}, {"max_tokens", o.llm.max_tokens}}.dump();
  internal::AnswerSource source = [client, cache, parameters](const std::string& prompt) {
    internal::SourcedAnswer a;
    const memory::CacheKey key{client->config().base_url, client->config().model, parameters, prompt};
    // a cache that fails (busy, full disk, corrupt page) is a miss, never a failed decision
    if (cache) {
      try {
        if (auto hit = cache->Find(key)) {
          a.text = *hit;
          a.cache_hit = true;
          return a;
        }
      } catch (const std::exception& e) {
        std::cerr << "hitf: response cache read failed (treated as a miss): " << e.what() << "\n";
      }
    }
    const LlmResult r = client->Complete(prompt);
    if (!r.ok()) {
      a.error = "llm " + std::string(LlmErrorKindName(r.error.kind)) + " after " + std::to_string(r.attempts) + " attempt(s): " + r.error.detail;
      return a;
    }
    a.text = r.reply->text;
    if (cache) {
      try {
        cache->Put(key, r.reply->text);
      } catch (const std::exception& e) {
        std::cerr << "hitf: response cache write failed (the reply is used, not stored): " << e.what() << "\n";
      }
    }
    return a;
  };
  return internal::MakeTextReasoner("openai", TemplateOf(o), std::move(source), FallbackOf(o));
}

std::unique_ptr<Reasoner> MakeReplay(const ReasonerOptions& o) {
  if (o.replay_file.empty()) throw InputError("replay_file", "", "the replay backend needs a recorded answers file (--replay FILE)");
  auto answers = std::make_shared<std::unordered_map<std::string, std::string>>();
  for (auto& a : ReadReplayFile(o.replay_file, o.json_limits)) (*answers)[a.prompt] = a.answer;
  internal::AnswerSource source = [answers, file = o.replay_file.string()](const std::string& prompt) {
    internal::SourcedAnswer a;
    if (auto it = answers->find(prompt); it != answers->end()) a.text = it->second;
    else a.error = "no recorded answer for this prompt in " + file;
    return a;
  };
  return internal::MakeTextReasoner("replay", TemplateOf(o), std::move(source), FallbackOf(o));
}

std::unique_ptr<Reasoner> MakeExec(const ReasonerOptions& o) {
  auto process = std::make_shared<internal::PolicyProcess>(o.policy);  // started here: a bad command fails before any run
  internal::JsonPolicy ask = [process](const nlohmann::json& query) { return process->Ask(query); };
  return internal::MakeJsonPolicyReasoner("exec", std::move(ask), FallbackOf(o));
}

struct Backend {
  const char* name;
  std::unique_ptr<Reasoner> (*make)(const ReasonerOptions&);
  bool runs_as_process;  // a policy process of its own (costly to start; its stderr is logged)
};

constexpr Backend kBackends[] = {
    {"embedded", MakeEmbedded, false},
    {"openai", MakeOpenAi, false},
    {"replay", MakeReplay, false},
    {"exec", MakeExec, true},
    {"random", [](const ReasonerOptions&) { return MakeRandomReasoner(0); }, false},
    {"majority", [](const ReasonerOptions&) { return MakeMajorityReasoner(); }, false},
};

}  // namespace

std::vector<std::string> ReasonerBackendNames() { return BackendNamesOf(kBackends); }

bool ReasonerRunsAsProcess(std::string_view backend) {
  for (const auto& b : kBackends) {
    if (backend == b.name) return b.runs_as_process;
  }
  return false;
}

std::unique_ptr<Reasoner> MakeReasoner(const ReasonerOptions& options) {
  for (const auto& b : kBackends) {
    if (options.backend == b.name) return b.make(options);
  }
  if (options.backend == "oracle") {
    throw InputError("backend", "", "the oracle baseline reads the seated user's hidden rules, so only hitf ablation can build it "
                                    "(it runs beside every policy there); choose a policy backend (valid: " + JoinNames(ReasonerBackendNames()) + ")");
  }
  throw InputError("backend", "", "unknown reasoner backend '" + options.backend + "' (valid: " + JoinNames(ReasonerBackendNames()) + ")");
}

}  // namespace hitf::reasoning
