// hitf_reasoning: the placement reasoner's text side — the paper's prompt (per ablation config)
// and the parser of the three-line answer contract. Independent of MuJoCo. The Reasoner
// interface and its backends (embedded, openai, replay) build on these.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>
#include <cstdint>

#include "common/common.h"

namespace hitf::reasoning {

/// Which evidence the reasoner may see (the paper's ablations): S1 names and positions only, S2
/// adds attribute tags, S3 adds the per-user history summary.
enum class AblationConfig { kS1, kS2, kS3 };
/// "S1" | "S2" | "S3" (case-insensitive); throws InputError otherwise.
AblationConfig ParseAblationConfig(std::string_view name);
std::string_view AblationConfigName(AblationConfig config);

/// An object as the reasoner sees it: name, attribute tags, and where it is (a desk region
/// letter or a named receptacle; empty when unknown).
struct ObjectView {
  std::string name;
  std::map<std::string, std::string> tags;
  std::string location;
};

/// The prompt template with its placeholders {history_summary}, {current_objects_summary},
/// {new_object_name} and {new_object_tags}.
class PromptTemplate {
 public:
  /// Reads a template file; InputError if unreadable or a placeholder is missing.
  static PromptTemplate Load(const std::filesystem::path& path);
  /// The shipped template, assets/prompts/placement.txt.
  static PromptTemplate LoadDefault();
  /// The prompt for a new object. The history summary is used only in S3 and tags only from S2
  /// on; what a config may not see is left out, not merely hidden.
  std::string Build(AblationConfig config, const std::string& history_summary,
                    const std::vector<ObjectView>& current_objects, const ObjectView& new_object) const;
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

/// A parsed answer: the three lines, with the recommended object resolved to a desk object.
struct ParsedAnswer {
  std::string analysis, rationale;
  std::string recommended_text;  // what the model wrote after "next to"
  std::string next_to;           // the desk object it resolves to, spelled as on the desk
};

/// Why an answer could not be used.
enum class ParseErrorKind { kEmpty, kNoRecommendation, kNoObjectNamed, kObjectNotOnDesk, kAmbiguous };
std::string_view ParseErrorKindName(ParseErrorKind kind);

struct ParseError {
  ParseErrorKind kind = ParseErrorKind::kEmpty;
  std::string detail;
};

/// Either a ParsedAnswer or a ParseError.
struct ParseResult {
  std::optional<ParsedAnswer> answer;
  ParseError error;
  bool ok() const { return answer.has_value(); }
};

/// Parses an answer against the objects on the desk. It accepts the exact three-line form, and
/// the deviations real models produce: markdown bold/italics, code fences, blank lines, missing or
/// other numbering, any letter case, trailing periods, quotes or angle brackets around the name,
/// and chatter before or after. The recommended object is matched case-insensitively, with '_',
/// '-' and spaces alike, then by containment, then by close spelling. Never throws on any input;
/// never returns an object that is not in `desk_objects`.
ParseResult ParseAnswer(std::string_view text, const std::vector<std::string>& desk_objects);

// ---------------------------------------------------------------------------------------------
// The OpenAI-compatible chat client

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

/// A chat-completions client over libcurl with TLS verification on. Retries 429, 5xx, timeouts
/// and transport errors with exponential backoff and jitter, honouring Retry-After, all within
/// the total budget; other failures return at once. Outcomes are values (LlmResult), never
/// exceptions. One thread at a time per client.
class OpenAiClient {
 public:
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
