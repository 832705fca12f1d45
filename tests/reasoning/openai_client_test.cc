// The chat client against an OpenAI-compatible server on loopback.
#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>
#include <httplib.h>

#include "reasoning/llm_client.h"
#include "reasoning/reasoning.h"
#include "tests/reasoning/fake_llm_server.h"

namespace hitf::reasoning {
namespace {

void ExpectNoKey(const LlmResult& r) { EXPECT_EQ(r.error.detail.find(kKey), std::string::npos) << r.error.detail; }

TEST(OpenAiClient, SendsTheChatRequestWithTheKeyAndReturnsTheContent) {
  FakeLlmServer server([](int, const httplib::Request&, httplib::Response& res) {
    res.set_content(Completion("1. Analysis: a\n2. Recommendation: place next to mug\n3. Rationale: b"), "application/json");
  });
  OpenAiClient client(FastConfig(server.url()), std::string(kKey));
  const LlmResult r = client.Complete("the prompt");
  ASSERT_TRUE(r.ok()) << LlmErrorKindName(r.error.kind) << " " << r.error.detail;
  EXPECT_NE(r.reply->text.find("place next to mug"), std::string::npos);
  EXPECT_EQ(r.reply->attempts, 1);
  EXPECT_EQ(server.last_auth(), std::string("Bearer ") + kKey);
  const auto body = nlohmann::json::parse(server.last_body());
  EXPECT_EQ(body["model"], "test-model");
  EXPECT_EQ(body["messages"][0]["content"], "the prompt");
  EXPECT_EQ(body["temperature"], 0.0);
}

TEST(OpenAiClient, HonoursRetryAfterOn429ThenSucceeds) {
  FakeLlmServer server([](int n, const httplib::Request&, httplib::Response& res) {
    if (n == 1) {
      res.status = 429;
      res.set_header("Retry-After", "1");
      return;
    }
    res.set_content(Completion("ok"), "application/json");
  });
  OpenAiClient client(FastConfig(server.url()), std::string(kKey));
  const LlmResult r = client.Complete("p");
  ASSERT_TRUE(r.ok()) << r.error.detail;
  EXPECT_EQ(r.reply->attempts, 2);
  EXPECT_GE(r.reply->elapsed_s, 0.95) << "waited as Retry-After asked";
  EXPECT_EQ(server.requests(), 2);
}

TEST(OpenAiClient, RetriesA500ThenSucceeds) {
  FakeLlmServer server([](int n, const httplib::Request&, httplib::Response& res) {
    if (n < 3) {
      res.status = 500;
      res.set_content("{\"error\": \"boom\"}", "application/json");
      return;
    }
    res.set_content(Completion("ok"), "application/json");
  });
  OpenAiClient client(FastConfig(server.url()), std::string(kKey));
  const LlmResult r = client.Complete("p");
  ASSERT_TRUE(r.ok()) << r.error.detail;
  EXPECT_EQ(r.reply->attempts, 3);
}

TEST(OpenAiClient, ClientErrorsAreNotRetried) {
  FakeLlmServer server([](int, const httplib::Request&, httplib::Response& res) { res.status = 401; });
  OpenAiClient client(FastConfig(server.url()), std::string(kKey));
  const LlmResult r = client.Complete("p");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error.kind, LlmErrorKind::kHttpStatus);
  EXPECT_EQ(r.error.http_status, 401);
  EXPECT_EQ(server.requests(), 1);
  ExpectNoKey(r);
}

TEST(OpenAiClient, ATimeoutEndsWithinTheBudget) {
  FakeLlmServer server([](int, const httplib::Request&, httplib::Response& res) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    res.set_content(Completion("late"), "application/json");
  });
  LlmConfig c = FastConfig(server.url());
  c.request_timeout_s = 0.3;
  c.total_budget_s = 1.0;
  OpenAiClient client(c, std::string(kKey));
  const LlmResult r = client.Complete("p");
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(r.error.kind == LlmErrorKind::kTimeout || r.error.kind == LlmErrorKind::kBudgetExceeded)
      << LlmErrorKindName(r.error.kind);
  EXPECT_LT(r.elapsed_s, c.total_budget_s + 0.3);
  EXPECT_GE(r.attempts, 2) << "timeouts are retried while the budget lasts";
  ExpectNoKey(r);
}

TEST(OpenAiClient, ASlowDripPastTheBudgetIsCutOff) {
  FakeLlmServer server([](int, const httplib::Request&, httplib::Response& res) {
    res.set_chunked_content_provider("application/json", [](size_t, httplib::DataSink& sink) {
      for (int i = 0; i < 40; ++i) {
        if (!sink.write(" ", 1)) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
      sink.done();
      return true;
    });
  });
  LlmConfig c = FastConfig(server.url());
  c.request_timeout_s = 5;
  c.total_budget_s = 1.0;
  OpenAiClient client(c, std::string(kKey));
  const LlmResult r = client.Complete("p");
  ASSERT_FALSE(r.ok());
  EXPECT_LT(r.elapsed_s, c.total_budget_s + 0.3);
}

TEST(OpenAiClient, MalformedAndHugeRepliesAreTypedErrors) {
  FakeLlmServer malformed([](int, const httplib::Request&, httplib::Response& res) {
    res.set_content("{\"choices\": [{\"message\": {\"content\": 42}}]", "application/json");
  });
  OpenAiClient c1(FastConfig(malformed.url()), std::string(kKey));
  const LlmResult m = c1.Complete("p");
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.error.kind, LlmErrorKind::kMalformedResponse);
  EXPECT_EQ(malformed.requests(), 1);

  FakeLlmServer huge([](int, const httplib::Request&, httplib::Response& res) {
    res.set_content(Completion(std::string(3 << 20, 'x')), "application/json");
  });
  OpenAiClient c2(FastConfig(huge.url()), std::string(kKey));
  const LlmResult h = c2.Complete("p");
  ASSERT_FALSE(h.ok());
  EXPECT_EQ(h.error.kind, LlmErrorKind::kResponseTooLarge);

  // a valid completion whose answer breaks the contract: the client delivers it, the parser refuses it
  FakeLlmServer chatty([](int, const httplib::Request&, httplib::Response& res) {
    res.set_content(Completion("I cannot help with that."), "application/json");
  });
  OpenAiClient c3(FastConfig(chatty.url()), std::string(kKey));
  const LlmResult v = c3.Complete("p");
  ASSERT_TRUE(v.ok());
  EXPECT_FALSE(ParseAnswer(v.reply->text, {"mug_green_ceramic"}).ok());
}

TEST(OpenAiClient, ADeeplyNestedReplyIsMalformedNotACrash) {
  // 100,000 nested arrays: parsed under the depth cap, refused as it is read
  FakeLlmServer deep([](int, const httplib::Request&, httplib::Response& res) {
    res.set_content("{\"choices\": " + std::string(100000, '[') + std::string(100000, ']') + "}", "application/json");
  });
  OpenAiClient client(FastConfig(deep.url()), std::string(kKey));
  const LlmResult r = client.Complete("p");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error.kind, LlmErrorKind::kMalformedResponse);
}

TEST(OpenAiClient, OnlyHttpAndHttpsWithoutCredentialsInTheUrl) {
  EXPECT_NO_THROW(CheckLlmBaseUrl("http://127.0.0.1:8080/v1"));
  EXPECT_NO_THROW(CheckLlmBaseUrl("https://api.openai.com/v1"));
  for (const char* bad : {"file:///etc/passwd", "ftp://example.com/v1", "gopher://127.0.0.1/", "not a url", ""}) {
    EXPECT_THROW(CheckLlmBaseUrl(bad), InputError) << bad;
  }
  try {
    CheckLlmBaseUrl("http://user:PW-secret@127.0.0.1:9/v1");
    ADD_FAILURE() << "credentials in the URL were accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("HITF_LLM_API_KEY"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find("PW-secret"), std::string::npos) << "the password was echoed: " << e.what();
  }
  EXPECT_THROW(OpenAiClient(FastConfig("file:///etc/passwd"), std::nullopt), InputError);
  EXPECT_THROW(OpenAiClient(FastConfig("http://u@127.0.0.1:9/v1"), std::nullopt), InputError);
}

TEST(OpenAiClient, NoServerIsATransportErrorWithinTheBudget) {
  LlmConfig c = FastConfig("http://127.0.0.1:9/v1");  // the discard port: nothing listens
  c.total_budget_s = 0.8;
  OpenAiClient client(c, std::string(kKey));
  const LlmResult r = client.Complete("p");
  ASSERT_FALSE(r.ok());
  EXPECT_LT(r.elapsed_s, c.total_budget_s + 0.3);
  ExpectNoKey(r);
}

TEST(OpenAiClient, TheKeyComesFromTheEnvironment) {
  unsetenv("HITF_LLM_API_KEY");
  unsetenv("OPENAI_API_KEY");
  EXPECT_FALSE(ApiKeyFromEnvironment().has_value());
  setenv("OPENAI_API_KEY", "from-openai", 1);
  EXPECT_EQ(ApiKeyFromEnvironment(), "from-openai");
  setenv("HITF_LLM_API_KEY", "from-hitf", 1);
  EXPECT_EQ(ApiKeyFromEnvironment(), "from-hitf") << "HITF_LLM_API_KEY wins";
  unsetenv("HITF_LLM_API_KEY");
  unsetenv("OPENAI_API_KEY");
}

}  // namespace
}  // namespace hitf::reasoning
