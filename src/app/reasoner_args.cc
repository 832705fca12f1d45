#include "app/internal/reasoner_args.h"

#include "common/common.h"

namespace hitf::app {

std::vector<OptionSpec> ReasonerOptionSpecs() {
  return {
      {"backend", "NAME", "reasoner backend: " + JoinNames(reasoning::ReasonerBackendNames()) + " (default: embedded, or the reasoner config's)", ""},
      {"reasoner-config", "FILE", "reasoner options as JSON (backend, llm, llm_cache, cache_mode, replay_file, prompt_template, ...)", ""},
      {"llm-url", "URL", "OpenAI-compatible base URL (openai backend)", ""},
      {"llm-model", "NAME", "model name (openai backend)", ""},
      {"llm-cache", "FILE", "response cache file (openai backend)", ""},
      {"llm-cache-mode", "MODE", "off | read | readwrite", ""},
      {"replay", "FILE", "recorded answers (replay backend)", ""},
      {"prompt-template", "FILE", "prompt template instead of the paper's assets/prompts/placement.txt (assets/prompts/placement_strict.txt is a stricter one)", ""},
      {"policy-cmd", "\"CMD ARGS\"", "the policy command of the exec backend (JSONL on its stdin and stdout; see docs/policies.md)", ""},
      {"policy-timeout", "S", "exec backend: seconds per decision before the policy is stopped and restarted (default 10)", ""},
      {"no-fallback", "", "report a failed LLM, replay or exec answer instead of letting the embedded reasoner decide", ""},
  };
}

reasoning::ReasonerOptions ReasonerOptionsFromArgs(const Args& args, const reasoning::ReasonerOptions& base) {
  reasoning::ReasonerOptions options = base;
  const JsonLimits limits = JsonLimitsFromArgs(args);
  if (auto file = args.Get("reasoner-config")) options = reasoning::ReasonerOptions::FromJson(ReadJsonFile(*file, limits), *file);
  options.json_limits = limits;
  if (auto v = args.Get("backend")) options.backend = *v;
  if (auto v = args.Get("llm-url")) options.llm.base_url = *v;
  if (auto v = args.Get("llm-model")) options.llm.model = *v;
  if (auto v = args.Get("llm-cache")) options.llm_cache = *v;
  if (auto v = args.Get("llm-cache-mode")) options.cache_mode = memory::ParseCacheMode(*v);
  if (auto v = args.Get("replay")) options.replay_file = *v;
  if (auto v = args.Get("prompt-template")) options.prompt_template = *v;
  if (auto v = args.Get("policy-cmd")) {
    options.policy.command = *v;
    if (!args.Get("backend")) options.backend = "exec";  // a command says which backend runs it
  }
  if (args.Get("policy-timeout")) options.policy.timeout_s = args.Number("policy-timeout", 0.001, 3600);
  if ((args.Get("policy-cmd") || args.Get("policy-timeout")) && options.backend != "exec") {
    throw UsageError("--policy-cmd and --policy-timeout are for --backend exec, not " + options.backend);
  }
  if (args.Flag("no-fallback")) options.fallback_to_embedded = false;
  return options;
}

}  // namespace hitf::app
