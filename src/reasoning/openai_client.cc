// The only file that includes curl.
#include <curl/curl.h>

#include <algorithm>
#include <chrono>
#include <mutex>
#include <cstdlib>
#include <random>
#include <thread>

#include "reasoning/llm_client.h"
#include "common/common.h"
#include "common/enum_table.h"

namespace hitf::reasoning {
namespace {

using Clock = std::chrono::steady_clock;

struct Transfer {
  std::string body;
  size_t limit = 0;
  bool too_large = false;
  std::optional<double> retry_after_s;
};

size_t OnBody(char* data, size_t size, size_t count, void* user) {
  auto* t = static_cast<Transfer*>(user);
  const size_t n = size * count;
  if (t->body.size() + n > t->limit) {
    t->too_large = true;
    return 0;  // aborts the transfer
  }
  t->body.append(data, n);
  return n;
}

size_t OnHeader(char* data, size_t size, size_t count, void* user) {
  auto* t = static_cast<Transfer*>(user);
  const std::string line(data, size * count);
  const std::string key = "retry-after:";
  if (line.size() > key.size()) {
    std::string head = line.substr(0, key.size());
    for (char& c : head) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (head == key) {
      char* end = nullptr;
      const double v = std::strtod(line.c_str() + key.size(), &end);
      if (end != line.c_str() + key.size() && v >= 0) t->retry_after_s = v;  // seconds (HTTP-date is not used by LLM servers)
    }
  }
  return size * count;
}

struct Attempt {
  std::optional<std::string> text;
  LlmError error;
  bool retryable = false;
  std::optional<double> retry_after_s;
  bool fatal = false;  // no request could be sent: no retry at all
};

// what an attempt's transfer came to: a timeout, a transport error, an HTTP status or a reply
void Classify(const Transfer& t, CURLcode rc, long status, long attempt_ms, const LlmConfig& config, Attempt* out) {
  Attempt& a = *out;
  a.retry_after_s = t.retry_after_s;
  if (t.too_large) {
    a.error = {LlmErrorKind::kResponseTooLarge, "the reply exceeds " + std::to_string(config.max_response_bytes) + " bytes", int(status)};
  } else if (rc == CURLE_OPERATION_TIMEDOUT) {
    a.error = {LlmErrorKind::kTimeout, "no complete reply within " + std::to_string(attempt_ms) + " ms", int(status)};
    a.retryable = true;
  } else if (rc != CURLE_OK) {
    a.error = {LlmErrorKind::kTransport, curl_easy_strerror(rc), 0};
    a.retryable = true;
  } else if (status == 429 || status >= 500) {
    a.error = {LlmErrorKind::kHttpStatus, "HTTP " + std::to_string(status), int(status)};
    a.retryable = true;
  } else if (status != 200) {
    a.error = {LlmErrorKind::kHttpStatus, "HTTP " + std::to_string(status), int(status)};
  } else {
    nlohmann::json reply;  // discarded (not an object) when malformed or nested past the cap
    try {
      reply = ParseJsonText(t.body);
    } catch (const JsonParseFailure&) {
    }
    const nlohmann::json* content = nullptr;
    if (reply.is_object() && reply.contains("choices") && reply["choices"].is_array() && !reply["choices"].empty()) {
      const auto& first = reply["choices"][0];
      if (first.is_object() && first.contains("message") && first["message"].is_object() &&
          first["message"].contains("content") && first["message"]["content"].is_string()) {
        content = &first["message"]["content"];
      }
    }
    if (content) {
      a.text = content->get<std::string>();
    } else {
      a.error = {LlmErrorKind::kMalformedResponse, "the reply is not a chat completion with choices[0].message.content", 200};
    }
  }
}

// one POST of `payload` to `url` within `remaining` seconds of the budget
Attempt Perform(const LlmConfig& config, const std::optional<std::string>& api_key, const std::string& url,
                const std::string& payload, double remaining) {
  Attempt a;
  // libcurl's global init is process-wide and not thread-safe before 7.84: once per process
  static std::once_flag curl_global;
  std::call_once(curl_global, [] { curl_global_init(CURL_GLOBAL_DEFAULT); });
  std::unique_ptr<CURL, void (*)(CURL*)> curl(curl_easy_init(), curl_easy_cleanup);
  std::unique_ptr<curl_slist, void (*)(curl_slist*)> headers(nullptr, curl_slist_free_all);
  if (!curl) {
    a.error = {LlmErrorKind::kTransport, "curl_easy_init failed", 0};
    a.fatal = true;
    return a;
  }
  curl_slist* h = curl_slist_append(nullptr, "Content-Type: application/json");
  if (api_key) h = curl_slist_append(h, ("Authorization: Bearer " + *api_key).c_str());
  headers.reset(h);
  Transfer t;
  t.limit = config.max_response_bytes;
  const long attempt_ms = long(1000 * std::min(config.request_timeout_s, remaining));
  curl_easy_setopt(curl.get(), CURLOPT_URL, url.c_str());
  // never file://, ftp://, ...: a curl that cannot be limited does not send at all
  if (curl_easy_setopt(curl.get(), CURLOPT_PROTOCOLS_STR, "http,https") != CURLE_OK ||
      curl_easy_setopt(curl.get(), CURLOPT_REDIR_PROTOCOLS_STR, "http,https") != CURLE_OK) {
    a.error = {LlmErrorKind::kTransport, "this libcurl cannot be limited to http and https", 0};
    a.fatal = true;
    return a;
  }
  curl_easy_setopt(curl.get(), CURLOPT_HTTPHEADER, headers.get());
  curl_easy_setopt(curl.get(), CURLOPT_POSTFIELDS, payload.c_str());
  curl_easy_setopt(curl.get(), CURLOPT_POSTFIELDSIZE, long(payload.size()));
  curl_easy_setopt(curl.get(), CURLOPT_CONNECTTIMEOUT_MS, long(1000 * config.connect_timeout_s));
  curl_easy_setopt(curl.get(), CURLOPT_TIMEOUT_MS, std::max(1L, attempt_ms));
  curl_easy_setopt(curl.get(), CURLOPT_NOSIGNAL, 1L);
  curl_easy_setopt(curl.get(), CURLOPT_SSL_VERIFYPEER, 1L);
  curl_easy_setopt(curl.get(), CURLOPT_SSL_VERIFYHOST, 2L);
  curl_easy_setopt(curl.get(), CURLOPT_WRITEFUNCTION, OnBody);
  curl_easy_setopt(curl.get(), CURLOPT_WRITEDATA, &t);
  curl_easy_setopt(curl.get(), CURLOPT_HEADERFUNCTION, OnHeader);
  curl_easy_setopt(curl.get(), CURLOPT_HEADERDATA, &t);
  const CURLcode rc = curl_easy_perform(curl.get());
  long status = 0;
  curl_easy_getinfo(curl.get(), CURLINFO_RESPONSE_CODE, &status);
  Classify(t, rc, status, attempt_ms, config, &a);
  return a;
}

}  // namespace

constexpr auto kLlmErrorKindNames = MakeEnumTable<LlmErrorKind>({{LlmErrorKind::kTimeout, "timeout"},
                                                                  {LlmErrorKind::kBudgetExceeded, "budget_exceeded"},
                                                                  {LlmErrorKind::kHttpStatus, "http_status"},
                                                                  {LlmErrorKind::kTransport, "transport"},
                                                                  {LlmErrorKind::kMalformedResponse, "malformed_response"},
                                                                  {LlmErrorKind::kResponseTooLarge, "response_too_large"}});

std::string_view LlmErrorKindName(LlmErrorKind kind) { return kLlmErrorKindNames.Name(kind); }

std::optional<std::string> ApiKeyFromEnvironment() {
  for (const char* name : {"HITF_LLM_API_KEY", "OPENAI_API_KEY"}) {
    if (const char* v = std::getenv(name); v && *v) return std::string(v);
  }
  return std::nullopt;
}

void CheckLlmBaseUrl(const std::string& url) {
  const auto fail = [](const std::string& reason) { throw InputError("llm.base_url", "", reason); };
  std::unique_ptr<CURLU, void (*)(CURLU*)> u(curl_url(), curl_url_cleanup);
  if (!u) throw std::runtime_error("curl_url failed");
  // the URL itself is never echoed: it may hold a password
  if (curl_url_set(u.get(), CURLUPART_URL, url.c_str(), 0) != CURLUE_OK) fail("not a valid URL");
  const auto part = [&](CURLUPart which) -> std::optional<std::string> {
    char* value = nullptr;
    if (curl_url_get(u.get(), which, &value, 0) != CURLUE_OK || !value) return std::nullopt;
    std::string text(value);
    curl_free(value);
    return text;
  };
  const std::string scheme = part(CURLUPART_SCHEME).value_or("");
  if (scheme != "http" && scheme != "https") fail("scheme '" + OneLine(scheme) + "' is not allowed (only http and https)");
  if (part(CURLUPART_USER) || part(CURLUPART_PASSWORD)) {
    fail("credentials in the URL are refused (they would reach the response cache and logs); put the key in $HITF_LLM_API_KEY");
  }
  if (part(CURLUPART_QUERY) || part(CURLUPART_FRAGMENT)) {
    fail("a query or fragment is refused (\"/chat/completions\" is appended to the URL, and a key belongs in $HITF_LLM_API_KEY)");
  }
}

OpenAiClient::OpenAiClient(LlmConfig config, std::optional<std::string> api_key)
    : config_(std::move(config)), api_key_(std::move(api_key)), rng_state_(SubSeed(config_.jitter_seed, "llm.jitter")) {
  CheckLlmBaseUrl(config_.base_url);
}

OpenAiClient::~OpenAiClient() = default;

LlmResult OpenAiClient::Complete(const std::string& prompt) {
  const auto start = Clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  const nlohmann::json request = {{"model", config_.model},
                                  {"temperature", config_.temperature},
                                  {"max_tokens", config_.max_tokens},
                                  {"messages", {{{"role", "user"}, {"content", prompt}}}}};
  const std::string payload = JsonText(request);
  const std::string url = config_.base_url + "/chat/completions";
  std::mt19937_64 rng(rng_state_);

  LlmResult result;
  for (int attempt = 1; attempt <= config_.max_attempts; ++attempt) {
    const double remaining = config_.total_budget_s - elapsed();
    if (remaining <= 0.01) {
      result.error = {LlmErrorKind::kBudgetExceeded, "the total time budget ran out before attempt " + std::to_string(attempt), 0};
      break;
    }
    result.attempts = attempt;
    const Attempt a = Perform(config_, api_key_, url, payload, remaining);
    if (a.fatal) {
      result.error = a.error;
      break;
    }
    if (a.text) {
      rng_state_ = rng();
      result.reply = LlmReply{*a.text, attempt, elapsed()};
      result.elapsed_s = result.reply->elapsed_s;
      return result;
    }
    result.error = a.error;
    if (!a.retryable || attempt == config_.max_attempts) break;
    // wait: Retry-After if the server gave one, else full-jitter exponential backoff
    const double cap = std::min(config_.backoff_max_s, config_.backoff_initial_s * double(1ull << std::min(attempt - 1, 20)));
    double wait = a.retry_after_s ? *a.retry_after_s : std::uniform_real_distribution<double>(0, cap)(rng);
    const double left = config_.total_budget_s - elapsed();
    if (wait >= left) {
      result.error.detail += "; no time left in the budget to retry";
      result.error.kind = result.error.kind == LlmErrorKind::kTimeout ? LlmErrorKind::kTimeout : LlmErrorKind::kBudgetExceeded;
      break;
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(wait));
  }
  rng_state_ = rng();
  result.elapsed_s = elapsed();
  return result;
}

}  // namespace hitf::reasoning
