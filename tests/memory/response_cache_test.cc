#include <fstream>

#include "tests/memory/memory_fixture.h"

namespace hitf::memory {
namespace {

const CacheKey kKey = {"http://127.0.0.1:8080/v1", "gpt-4o", R"({"max_tokens":256,"temperature":0})", "the prompt"};

TEST(ResponseCache, ReadWriteStoresAndFindsAcrossReopens) {
  const auto path = testing::TempDir() / "cache.db";
  {
    ResponseCache c = ResponseCache::Open(path, CacheMode::kReadWrite);
    EXPECT_FALSE(c.Find(kKey).has_value());
    c.Put(kKey, "2. Recommendation: place next to mug");
    EXPECT_EQ(c.Find(kKey), "2. Recommendation: place next to mug");
    EXPECT_EQ(c.hits(), 1);
    EXPECT_EQ(c.misses(), 1);
    c.Put(kKey, "replaced");
    EXPECT_EQ(c.size(), 1);
  }
  ResponseCache again = ResponseCache::Open(path, CacheMode::kRead);
  EXPECT_EQ(again.Find(kKey), "replaced");
}

TEST(ResponseCache, EveryPartOfTheKeyMatters) {
  ResponseCache c = ResponseCache::Open(testing::TempDir() / "cache.db", CacheMode::kReadWrite);
  c.Put(kKey, "reply");
  for (int part = 0; part < 4; ++part) {
    CacheKey k = kKey;
    std::string* fields[] = {&k.endpoint, &k.model, &k.parameters_json, &k.prompt};
    *fields[part] += " ";
    EXPECT_FALSE(c.Find(k).has_value()) << "part " << part;
  }
  // the parts are kept apart: moving text between them is another key
  CacheKey shifted = kKey;
  shifted.model = "gpt-4";
  shifted.parameters_json = "o" + kKey.parameters_json;
  EXPECT_FALSE(c.Find(shifted).has_value());
}

TEST(ResponseCache, ReadModeNeverWritesAndOffTouchesNothing) {
  const auto dir = testing::TempDir();
  EXPECT_THROW(ResponseCache::Open(dir / "absent.db", CacheMode::kRead), InputError) << "read mode needs a cache";
  EXPECT_FALSE(std::filesystem::exists(dir / "absent.db"));
  {
    ResponseCache c = ResponseCache::Open(dir / "c.db", CacheMode::kReadWrite);
    c.Put(kKey, "reply");
  }
  ResponseCache ro = ResponseCache::Open(dir / "c.db", CacheMode::kRead);
  CacheKey other = kKey;
  other.prompt = "another";
  ro.Put(other, "ignored");
  EXPECT_EQ(ro.size(), 1);
  ResponseCache off = ResponseCache::Open(dir / "never.db", CacheMode::kOff);
  off.Put(kKey, "x");
  EXPECT_FALSE(off.Find(kKey).has_value());
  EXPECT_FALSE(std::filesystem::exists(dir / "never.db"));
  EXPECT_EQ(ParseCacheMode("readwrite"), CacheMode::kReadWrite);
  EXPECT_THROW(ParseCacheMode("sometimes"), InputError);
}

TEST(ResponseCache, BadFilesAreRefused) {
  const auto dir = testing::TempDir();
  std::ofstream(dir / "text.db") << "not a database";
  EXPECT_THROW(ResponseCache::Open(dir / "text.db", CacheMode::kReadWrite), InputError);
  // a user store is not a response cache
  { Store s = Store::Open(dir / "store.db"); }
  try {
    ResponseCache::Open(dir / "store.db", CacheMode::kReadWrite);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("store.db"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hitf::memory
