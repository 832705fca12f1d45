#include <atomic>
#include <thread>

#include <gtest/gtest.h>

#include "memory/memory.h"

namespace hitf::memory {
namespace {

TEST(ExchangeCache, SetGetHasEraseAndListByPrefix) {
  ExchangeCache c;
  EXPECT_EQ(c.version(), 0u);
  c.Set(keys::kSceneInitial, {{"objects", {"cup"}}});
  c.Set("/hitf/scene/event", "O_new");
  c.Set("/hitfx", 1);
  c.Set("/config/seed", 7);
  EXPECT_TRUE(c.Has("/hitf/scene/initial"));
  EXPECT_EQ((*c.Get("/hitf/scene/initial"))["objects"][0], "cup");
  EXPECT_EQ(c.List("/hitf"), (std::vector<std::string>{"/hitf/scene/event", "/hitf/scene/initial"}));
  EXPECT_EQ(c.List("/").size(), 4u);
  EXPECT_TRUE(c.Erase("/hitfx"));
  EXPECT_FALSE(c.Erase("/hitfx"));
  EXPECT_FALSE(c.Get("/hitfx").has_value());
  EXPECT_EQ(c.ErasePrefix("/hitf/scene"), 2u);
  EXPECT_EQ(c.List("/"), (std::vector<std::string>{"/config/seed"}));
  for (const char* bad : {"", "hitf", "/hitf/", "//x", "/a b", "/a/../b"}) {
    EXPECT_THROW(c.Set(bad, 1), std::invalid_argument) << bad;
  }
}

TEST(ExchangeCache, TypedGettersNameTheKeyAndTheType) {
  ExchangeCache c;
  c.Set("/n", 2.5);
  c.Set("/i", 3);
  c.Set("/s", "x");
  c.Set("/b", true);
  EXPECT_EQ(c.GetNumber("/n"), 2.5);
  EXPECT_EQ(c.GetInteger("/i"), 3);
  EXPECT_EQ(c.GetString("/s"), "x");
  EXPECT_TRUE(c.GetBool("/b"));
  try {
    c.GetInteger("/s");
    FAIL();
  } catch (const CacheError& e) {
    EXPECT_NE(std::string(e.what()).find("'/s': expected an integer, found string"), std::string::npos) << e.what();
  }
  EXPECT_THROW(c.GetString("/missing"), CacheError);
}

TEST(ExchangeCache, VersionsAdvanceOnEveryMutationAndWaitersWake) {
  ExchangeCache c;
  c.Set("/a", 1);
  const uint64_t v1 = c.version();
  EXPECT_EQ(c.VersionOf("/a"), v1);
  c.Set("/b", 1);
  EXPECT_GT(c.version(), v1);
  EXPECT_EQ(c.VersionOf("/a"), v1);
  c.Erase("/a");
  EXPECT_EQ(c.VersionOf("/a"), c.version()) << "an erasure is a change readers can see";
  EXPECT_EQ(c.VersionOf("/never"), 0u);

  const uint64_t before = c.version();
  EXPECT_EQ(c.WaitForChange(before, std::chrono::milliseconds(20)), before) << "times out without a change";
  std::thread writer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    c.Set(keys::kRecommend, 1);
  });
  EXPECT_GT(c.WaitForChange(before, std::chrono::seconds(10)), before);
  writer.join();
  EXPECT_EQ(c.GetInteger(keys::kRecommend), 1);
}

TEST(ExchangeCache, ConcurrentTestAndSetHasExactlyOneWinnerPerRound) {
  ExchangeCache c;
  constexpr int kThreads = 8, kRounds = 500;
  std::atomic<int> wins{0};
  std::vector<std::atomic<int>> winners_per_round(kRounds);
  for (auto& w : winners_per_round) w = 0;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&] {
      for (int r = 0; r < kRounds; ++r) {
        // each round: the flag goes r -> r + 1 exactly once, whoever gets there first
        while (true) {
          const auto cur = c.Get(keys::kRecommendedPositionFlag);
          const int v = cur ? cur->get<int>() : 0;
          if (v > r) break;
          if (c.CompareAndSet(keys::kRecommendedPositionFlag, v == 0 && !cur ? nlohmann::json() : nlohmann::json(v), v + 1)) {
            ++wins;
            ++winners_per_round[v];
            break;
          }
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(wins.load(), kRounds);
  for (int r = 0; r < kRounds; ++r) EXPECT_EQ(winners_per_round[r].load(), 1) << "round " << r;
  EXPECT_EQ(c.GetInteger(keys::kRecommendedPositionFlag), kRounds);
  EXPECT_FALSE(c.CompareAndSet(keys::kRecommendedPositionFlag, 0, 5));
}

TEST(ExchangeCache, TaskResetClearsOnlyTheTaskNamespace) {
  ExchangeCache c;
  c.Set(keys::kSceneInitial, 1);
  c.Set(keys::kSceneEvent, "I_changed");
  c.Set(keys::kRecommend, 1);
  c.Set(keys::kRecommendedPositionFlag, 1);
  c.Set(keys::kPlacementPrompt, "...");
  c.Set(keys::kRecommendedPosition, {{"x", 0.1}});
  c.Set("/config/llm_model", "m");
  c.Set(keys::kActiveUser, "alice");
  c.ResetTask();
  EXPECT_EQ(c.List("/"), (std::vector<std::string>{"/config/llm_model", "/identity/active_user"}));
}

TEST(ExchangeCache, LatestValueOnlyAndDumps) {
  ExchangeCache c;
  c.Set(keys::kSceneEvent, "O_new");
  c.Set(keys::kSceneEvent, "O_moved");
  EXPECT_EQ(c.GetString(keys::kSceneEvent), "O_moved");
  c.Set("/hitf/scene", "also a value");
  c.Set("/config/list", {1, "two"});
  const auto j = c.DumpJson();
  EXPECT_EQ(j["hitf"]["scene"]["event"], "O_moved");
  EXPECT_EQ(j["hitf"]["scene"]["_value"], "also a value");
  const std::string yaml = c.DumpYaml();
  EXPECT_NE(yaml.find("\"event\": \"O_moved\""), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("- \"two\""), std::string::npos) << yaml;
  EXPECT_EQ(ExchangeCache().DumpYaml(), "{}\n");
  // a key holding an object and a key below it stay apart
  ExchangeCache nested;
  nested.Set("/a", {{"x", 1}});
  nested.Set("/a/x", 2);
  const auto d = nested.DumpJson();
  EXPECT_EQ(d["a"]["_value"]["x"], 1);
  EXPECT_EQ(d["a"]["x"], 2);
}

TEST(ObjectMemory, ALabelIsNewOncePerEpisode) {
  ObjectMemory m;
  EXPECT_TRUE(m.Observe("cup", {1.0, {{"x", 0.1}}}));
  EXPECT_FALSE(m.Observe("cup", {2.0, {{"x", 0.2}}}));
  EXPECT_TRUE(m.Observe("pen", {2.5, {}}));
  ASSERT_EQ(m.Sightings("cup").size(), 2u);
  EXPECT_EQ(m.Sightings("cup")[1].data["x"], 0.2);
  EXPECT_TRUE(m.Sightings("watch").empty());
  EXPECT_EQ(m.Labels(), (std::vector<std::string>{"cup", "pen"}));
  m.Clear();
  EXPECT_TRUE(m.Observe("cup", {0.0, {}})) << "a new episode starts fresh";
}

}  // namespace
}  // namespace hitf::memory
