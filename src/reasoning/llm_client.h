// hitf_reasoning: the OpenAI-compatible chat-completions client over libcurl (any endpoint that
// speaks the API: OpenAI, a llama.cpp server, Ollama's /v1, vLLM), its configuration and its
// typed outcomes. The openai backend asks through it. Independent of MuJoCo.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace hitf::reasoning {

/// Where and how to ask an OpenAI-compatible chat-completions endpoint (OpenAI, a llama.cpp
/// server, Ollama's /v1, vLLM). Times in seconds.
struct LlmConfig {
  std::string base_url = "https://api.openai.com/v1";  // "/chat/completions" is appended
  std::string model = "gpt-4o";
  double temperature = 0.0;
  int max_tokens = 256;
  double connect_timeout_s = 5;
  double request_timeout_s = 30;   // one attempt, transfer included
  double total_budget_s = 60;      // all attempts and waits together
  int max_attempts = 4;
  double backoff_initial_s = 0.5;  // exponential backoff with full jitter, capped
  double backoff_max_s = 8;
  size_t max_response_bytes = 1 << 20;
  uint64_t jitter_seed = 0;        // the client's own RNG (deterministic waits in tests)
};

/// Why a completion failed.
enum class LlmErrorKind { kTimeout, kBudgetExceeded, kHttpStatus, kTransport, kMalformedResponse, kResponseTooLarge };
std::string_view LlmErrorKindName(LlmErrorKind kind);

struct LlmError {
  LlmErrorKind kind = LlmErrorKind::kTransport;
  std::string detail;  // never contains the API key
  int http_status = 0;
};

/// A completion: the assistant's text and what it took to get it.
struct LlmReply {
  std::string text;
  int attempts = 0;
  double elapsed_s = 0;
};

struct LlmResult {
  std::optional<LlmReply> reply;
  LlmError error;
  int attempts = 0;
  double elapsed_s = 0;
  bool ok() const { return reply.has_value(); }
};

/// The API key from the environment: $HITF_LLM_API_KEY, else $OPENAI_API_KEY; nullopt if neither.
/// Keys come only from there and are never logged or stored.
std::optional<std::string> ApiKeyFromEnvironment();

/// Checks an LLM base URL: http or https only, and no user name or password in it (a key belongs
/// in $HITF_LLM_API_KEY, never in a URL that reaches caches and logs). InputError naming
/// llm.base_url otherwise.
void CheckLlmBaseUrl(const std::string& url);

/// A chat-completions client over libcurl with TLS verification on, speaking only http and
/// https. Retries 429, 5xx, timeouts and transport errors with exponential backoff and jitter,
/// honouring Retry-After, all within the total budget; other failures return at once. Replies
/// are parsed under the JSON depth cap. Outcomes are values (LlmResult), never exceptions. One
/// thread at a time per client.
class OpenAiClient {
 public:
  /// Throws InputError when the config's base URL fails CheckLlmBaseUrl.
  OpenAiClient(LlmConfig config, std::optional<std::string> api_key);
  ~OpenAiClient();
  OpenAiClient(const OpenAiClient&) = delete;
  OpenAiClient& operator=(const OpenAiClient&) = delete;
  LlmResult Complete(const std::string& prompt);
  const LlmConfig& config() const { return config_; }

 private:
  LlmConfig config_;
  std::optional<std::string> api_key_;
  uint64_t rng_state_;
};

}  // namespace hitf::reasoning
