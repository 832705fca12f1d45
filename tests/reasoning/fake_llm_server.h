// A loopback OpenAI-compatible chat server for the reasoning tests (cpp-httplib), and the helpers
// the client and backend tests share.
#pragma once

#include <atomic>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "reasoning/llm_client.h"

namespace hitf::reasoning {

inline constexpr char kKey[] = "sk-test-SECRET-0123456789";

inline std::string Completion(const std::string& content) {
  return nlohmann::json{{"id", "x"}, {"object", "chat.completion"},
                        {"choices", {{{"index", 0}, {"message", {{"role", "assistant"}, {"content", content}}}}}}}
      .dump();
}

// a loopback server whose behaviour each test sets; it counts requests and keeps what it saw
class FakeLlmServer {
 public:
  using Handler = std::function<void(int request_number, const httplib::Request&, httplib::Response&)>;
  explicit FakeLlmServer(Handler handler) : handler_(std::move(handler)) {
    server_.Post("/v1/chat/completions", [this](const httplib::Request& req, httplib::Response& res) {
      const int n = ++requests_;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        last_auth_ = req.get_header_value("Authorization");
        last_body_ = req.body;
      }
      handler_(n, req, res);
    });
    port_ = server_.bind_to_any_port("127.0.0.1");  // listening from here on; accepts queue
    thread_ = std::thread([this] { server_.listen_after_bind(); });
  }
  ~FakeLlmServer() {
    server_.stop();
    thread_.join();
  }
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_) + "/v1"; }
  int requests() const { return requests_; }
  std::string last_auth() {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_auth_;
  }
  std::string last_body() {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_body_;
  }

 private:
  Handler handler_;
  httplib::Server server_;
  int port_ = 0;
  std::thread thread_;
  std::atomic<int> requests_{0};
  std::mutex mutex_;
  std::string last_auth_, last_body_;
};

inline LlmConfig FastConfig(const std::string& url) {
  LlmConfig c;
  c.base_url = url;
  c.model = "test-model";
  c.request_timeout_s = 1.0;
  c.total_budget_s = 3.0;
  c.backoff_initial_s = 0.05;
  c.backoff_max_s = 0.2;
  return c;
}

}  // namespace hitf::reasoning
