#include "common/stage_clock.h"

#include <thread>

#include <gtest/gtest.h>

namespace hitf {
namespace {

TEST(StageClock, AddsPerStageSumsClocksAndRoundTripsThroughJson) {
  StageClock a;
  a.Add("render", 0.5);
  a.Add("render", 0.25);
  a.Add("physics", 1.0);
  StageClock b;
  b.Add("physics", 2.0);
  b.Add("arm", 3.0);
  a += b;
  EXPECT_DOUBLE_EQ(a.seconds().at("render"), 0.75);
  EXPECT_DOUBLE_EQ(a.seconds().at("physics"), 3.0);
  EXPECT_DOUBLE_EQ(a.seconds().at("arm"), 3.0);
  const StageClock back = StageClock::FromJson(a.ToJson());
  EXPECT_EQ(back.seconds(), a.seconds());
  EXPECT_TRUE(StageClock::FromJson(nlohmann::json::object()).seconds().empty());
}

TEST(StageClock, AScopeAddsTheTimeItLasted) {
  StageClock clock;
  {
    auto timed = clock.Time("wait");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_GE(clock.seconds().at("wait"), 0.019);
  StageClock::Scope nowhere(nullptr, "nothing");  // a null clock times nothing
  EXPECT_EQ(clock.seconds().size(), 1u);
}

TEST(StageClock, FromJsonRefusesWhatIsNotSecondsByStage) {
  for (const char* bad : {"[]", "3", R"({"render": -1})", R"({"render": "fast"})", "null"}) {
    EXPECT_THROW(StageClock::FromJson(nlohmann::json::parse(bad)), std::invalid_argument) << bad;
  }
}

}  // namespace
}  // namespace hitf
