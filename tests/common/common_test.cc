#include <fstream>

#include <gtest/gtest.h>

#include "common/common.h"

namespace hitf {
namespace {

TEST(ParseJsonText, RefusesHostileInputWithAReason) {
  EXPECT_EQ(ParseJsonText(R"({"a": [1, 2.5, "x"]})")["a"][1], 2.5);
  auto reason = [](const std::string& text) {
    try {
      ParseJsonText(text);
    } catch (const JsonParseFailure& e) {
      return std::string(e.what());
    }
    return std::string("parsed");
  };
  EXPECT_NE(reason(std::string(100000, '[')).find("nested deeper than 64 levels"), std::string::npos);
  EXPECT_EQ(reason(std::string(64, '[') + std::string(64, ']')), "parsed") << "64 levels are allowed";
  EXPECT_NE(reason(std::string(65, '[') + std::string(65, ']')).find("nested deeper"), std::string::npos);
  EXPECT_NE(reason(R"({"n": 1e400})").find("out of range"), std::string::npos);
  EXPECT_NE(reason("{\"s\": \"\xff\"}"), "parsed");
  EXPECT_NE(reason("{\"a\":\n  [1,\n  }"), "parsed");
  // a file: the file and the reason, one line
  const auto path = std::filesystem::temp_directory_path() / "hitf_parse_overflow.json";
  std::ofstream(path) << R"({"seed": 1e400})";
  try {
    ReadJsonFile(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path.string());
    EXPECT_NE(std::string(e.what()).find("out of range"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
  EXPECT_THROW(ReadJsonFile(std::filesystem::temp_directory_path()), InputError) << "a folder is not a JSON file";
}

TEST(JsonReader, NamesFileAndDottedFieldInErrors) {
  const auto j = nlohmann::json::parse(R"({"a": {"b": [1, {"c": "x"}]}, "n": "str"})");
  JsonReader r(j, "f.json");
  try {
    r.Child("a").Child("b").Element(1).Number("c");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "f.json: a.b[1].c: expected a number");
    EXPECT_EQ(e.file(), "f.json");
    EXPECT_EQ(e.field(), "a.b[1].c");
  }
  EXPECT_THROW(r.Integer("n"), InputError);
  EXPECT_THROW(r.String("missing"), InputError);
  EXPECT_EQ(r.String("missing", "fallback"), "fallback");
  EXPECT_THROW(r.RejectUnknownKeys({"a"}), InputError);
  EXPECT_NO_THROW(r.RejectUnknownKeys({"a", "n"}));
}

TEST(ReadJsonFile, ReportsMissingFilesAndSyntaxErrorLines) {
  EXPECT_THROW(ReadJsonFile("/nonexistent/x.json"), InputError);
  const auto path = std::filesystem::temp_directory_path() / "hitf_common_bad.json";
  std::ofstream(path) << "{\n  \"a\": 1,\n  \"b\": ]\n}\n";
  try {
    ReadJsonFile(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

TEST(SubSeed, IsStableAndSeparatesStreams) {
  EXPECT_EQ(SubSeed(7, "world.layout"), SubSeed(7, "world.layout"));
  EXPECT_NE(SubSeed(7, "world.layout"), SubSeed(7, "face.features"));
  EXPECT_NE(SubSeed(7, "world.layout"), SubSeed(8, "world.layout"));
  // pinned: changing the derivation would silently change every recorded layout
  EXPECT_EQ(SubSeed(1, "world.layout"), 0x07628d723067220full);
}

}  // namespace
}  // namespace hitf
