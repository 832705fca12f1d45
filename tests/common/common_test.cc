#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <fstream>
#include <sstream>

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

TEST(JsonLimits, CapFilesAndLinesBeforeParsing) {
  const auto dir = std::filesystem::temp_directory_path() / ("hitf_limits_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  JsonLimits small;
  small.max_file_bytes = 100;
  small.max_line_bytes = 50;
  std::ofstream(dir / "big.json") << "[" << std::string(200, ' ') << "]";
  EXPECT_NO_THROW(ReadJsonFile(dir / "big.json"));
  try {
    ReadJsonFile(dir / "big.json", small);
    FAIL() << "a file past the cap was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("larger than the input cap"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find("--max-input-mb"), std::string::npos) << "no flag is named where none was given: " << e.what();
  }
  small.raise_hint = "--max-input-mb sets it";
  try {
    ReadJsonFile(dir / "big.json", small);
    FAIL() << "a file past the cap was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("(--max-input-mb sets it)"), std::string::npos) << e.what();
  }
  // a key given twice is refused, not resolved silently to the last one
  std::ofstream(dir / "twice.json") << R"({"user_id": "alice", "rules": [{"when": {}, "region": "A", "region": "B"}]})";
  try {
    ReadJsonFile(dir / "twice.json");
    FAIL() << "a duplicate key was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("\"region\" is given twice"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "apart.json") << R"([{"region": "A"}, {"region": "B", "nested": {"region": "C"}}])";
  EXPECT_NO_THROW(ReadJsonFile(dir / "apart.json")) << "the same key in different objects is fine";
  std::ofstream(dir / "lines.jsonl") << "{\"a\": 1}\n{\"b\": \"" << std::string(100, 'x') << "\"}\n{\"c\": 3}\n";
  std::vector<std::string> seen;
  try {
    ForEachJsonLine(dir / "lines.jsonl", "lines", [&](const nlohmann::json&, const std::string& where) { seen.push_back(where); }, small);
    FAIL() << "a line past the cap was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("lines.jsonl:2: line longer than the input cap"), std::string::npos) << e.what();
  }
  EXPECT_EQ(seen.size(), 1u);
  // a bounded read drops the rest of a long line and goes on with the next
  std::istringstream in("short\n" + std::string(1000, 'y') + "\nlast");
  std::string line;
  bool too_long = false;
  ASSERT_TRUE(ReadLineBounded(in, line, 10, too_long));
  EXPECT_EQ(line, "short");
  EXPECT_FALSE(too_long);
  ASSERT_TRUE(ReadLineBounded(in, line, 10, too_long));
  EXPECT_TRUE(too_long);
  EXPECT_EQ(line.size(), 10u);
  ASSERT_TRUE(ReadLineBounded(in, line, 10, too_long));
  EXPECT_EQ(line, "last");
  EXPECT_FALSE(ReadLineBounded(in, line, 10, too_long));
  std::filesystem::remove_all(dir);
}

TEST(SafeFileName, RefusesEverythingThatIsNotAPlainName) {
  for (const char* ok : {"u1", "episode_03-a.b", "S3", "A"}) EXPECT_TRUE(IsSafeFileName(ok)) << ok;
  for (const char* bad : {"", ".", "..", ".hidden", "../../victims/v1", "/abs/path", "a/b", "a\\b", "a b", "x\n", "caf\xc3\xa9"}) {
    EXPECT_FALSE(IsSafeFileName(bad)) << bad;
  }
  EXPECT_FALSE(IsSafeFileName(std::string(101, 'a'))) << "input names are held to 100 characters";
  // ... so that the names built from them (name, seed, lighting, suffix) fit a file system's 255
  EXPECT_NO_THROW(SafeChildPath("/out", std::string(100, 'a') + "_seed18446744073709551615_" + std::string(100, 'b') + ".db", "store"));
  EXPECT_THROW(SafeChildPath("/out", std::string(256, 'a'), "store"), InputError);
  EXPECT_EQ(SafeChildPath("/out/stores", "u1_seed0.db", "store"), std::filesystem::path("/out/stores/u1_seed0.db"));
  try {
    SafeChildPath("/out/stores", "../../../../victims/v1_seed0.db", "episode store");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "episode store");
    EXPECT_NE(std::string(e.what()).find("cannot name a file"), std::string::npos) << e.what();
  }
}

TEST(TextOutput, OneLineUtf8CheckAndReplacingDumps) {
  EXPECT_EQ(OneLine("database is corrupt:\n*** in database main ***\r\nPage 3:\tbad"), "database is corrupt: *** in database main *** Page 3: bad");
  EXPECT_EQ(OneLine("bell\x07"), "bell?");
  // what a policy writes, made safe to print: escapes (ESC and the C1 CSI) go, lines and tabs stay
  EXPECT_EQ(WithoutControls("red\x1b[31m text\x1b[0m\nnext\tline \xc2\x9b" "2J caf\xc3\xa9"), "red?[31m text?[0m\nnext\tline ?2J caf\xc3\xa9");
  EXPECT_EQ(std::string(InputError("f.db", "", "line one\nline two").what()), "f.db: line one line two");
  EXPECT_TRUE(IsValidUtf8("plain"));
  EXPECT_TRUE(IsValidUtf8("caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80"));
  for (const char* bad : {"\xff", "\xc3", "\xc0\xaf", "\xed\xa0\x80", "\xf4\x90\x80\x80", "a\xe2\x82"}) {
    EXPECT_FALSE(IsValidUtf8(bad)) << bad;
  }
  EXPECT_EQ(JsonText(nlohmann::json{{"id", "u\xff"}}), "{\"id\":\"u\xef\xbf\xbd\"}");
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
