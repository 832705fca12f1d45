// Param tables: a config to JSON and back, and the errors a strict reader gives.
#include "common/params.h"

#include <gtest/gtest.h>

namespace hitf {
namespace {

struct Toy {
  int count = 3;
  double share = 0.5;
  bool loud = true;
  std::string name = "a";
  std::vector<std::string> tags = {"x"};
  std::optional<int> limit;
};

std::vector<Param<Toy>> ToyParams() {
  std::vector<Param<Toy>> p(6);
  p[0] = {"count", "count", ParamType::kInteger, "N", "how many", 1, 10};
  p[0].get = [](const Toy& t) { return nlohmann::json(t.count); };
  p[0].set = [](Toy& t, const nlohmann::json& v) { t.count = int(v.get<int64_t>()); };
  p[1] = {"inner.share", "share", ParamType::kNumber, "X", "a share", 0, 1};
  p[1].get = [](const Toy& t) { return nlohmann::json(t.share); };
  p[1].set = [](Toy& t, const nlohmann::json& v) { t.share = v.get<double>(); };
  p[2] = {"inner.loud", "loud", ParamType::kFlag, "", "speaks up"};
  p[2].get = [](const Toy& t) { return nlohmann::json(t.loud); };
  p[2].set = [](Toy& t, const nlohmann::json& v) { t.loud = v.get<bool>(); };
  p[3] = {"name", "name", ParamType::kText, "NAME", "one of a, b"};
  p[3].choices = {"a", "b"};
  p[3].get = [](const Toy& t) { return nlohmann::json(t.name); };
  p[3].set = [](Toy& t, const nlohmann::json& v) { t.name = v.get<std::string>(); };
  p[4] = {"tags", "tags", ParamType::kList, "LIST", "tags"};
  p[4].get = [](const Toy& t) { return nlohmann::json(t.tags); };
  p[4].set = [](Toy& t, const nlohmann::json& v) { t.tags = v.get<std::vector<std::string>>(); };
  p[5] = {"limit", "limit", ParamType::kInteger, "N", "a limit (default: none)", 0, 5};
  p[5].nullable = true;
  p[5].get = [](const Toy& t) { return t.limit ? nlohmann::json(*t.limit) : nlohmann::json(); };
  p[5].set = [](Toy& t, const nlohmann::json& v) {
    if (!v.is_null()) t.limit = int(v.get<int64_t>());
  };
  return p;
}

std::string ErrorOf(const nlohmann::json& j) {
  try {
    ParamsFromJson(ToyParams(), j, "toy.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Params, ToJsonAndBackGiveTheSameConfig) {
  Toy t;
  t.count = 7;
  t.share = 0.25;
  t.loud = false;
  t.name = "b";
  t.tags = {"p", "q"};
  t.limit = 2;
  const nlohmann::json j = ParamsToJson(ToyParams(), t);
  EXPECT_EQ(j["inner"]["share"], 0.25);  // dotted keys nest
  EXPECT_EQ(j["limit"], 2);
  const Toy back = ParamsFromJson(ToyParams(), j, "toy.json");
  EXPECT_EQ(ParamsToJson(ToyParams(), back), j);
  // absent keys keep the base's values; null is "unset" for a nullable one
  const Toy partial = ParamsFromJson(ToyParams(), {{"count", 9}, {"limit", nullptr}}, "toy.json");
  EXPECT_EQ(partial.count, 9);
  EXPECT_EQ(partial.name, "a");
  EXPECT_FALSE(partial.limit.has_value());
  EXPECT_TRUE(ParamsToJson(ToyParams(), Toy{})["limit"].is_null());
}

TEST(Params, TheReaderNamesTheFileTheKeyAndTheReason) {
  EXPECT_EQ(ErrorOf({{"colour", 1}}), "toy.json: colour: unknown key (valid: count, inner, limit, name, tags)");
  EXPECT_EQ(ErrorOf({{"inner", {{"sharp", 1}}}}), "toy.json: inner.sharp: unknown key (valid: loud, share)");
  EXPECT_EQ(ErrorOf({{"inner", 3}}), "toy.json: inner: must be a JSON object");
  EXPECT_EQ(ErrorOf({{"count", 0}}), "toy.json: count: must lie in [1, 10]");
  EXPECT_EQ(ErrorOf({{"count", 2.5}}), "toy.json: count: must be a whole number");
  EXPECT_EQ(ErrorOf({{"inner", {{"share", "half"}}}}), "toy.json: inner.share: must be a number");
  EXPECT_EQ(ErrorOf({{"inner", {{"loud", 1}}}}), "toy.json: inner.loud: must be true or false");
  EXPECT_EQ(ErrorOf({{"name", "c"}}), "toy.json: name: 'c' is not one of a, b");
  EXPECT_EQ(ErrorOf({{"tags", {"p", 3}}}), "toy.json: tags: must be a list of strings");
  EXPECT_EQ(ErrorOf({{"limit", nullptr}}), "");
  EXPECT_EQ(ErrorOf({{"count", nullptr}}), "toy.json: count: must be a whole number");
  EXPECT_EQ(ErrorOf(nlohmann::json::array()), "toy.json: must be a JSON object");
}

TEST(Params, AFlagWhoseDefaultIsTrueIsGivenAsNo) {
  const auto params = ToyParams();
  EXPECT_EQ(params[2].Option(Toy{}), "no-loud");
  EXPECT_EQ(params[0].Option(Toy{}), "count");
}

}  // namespace
}  // namespace hitf
