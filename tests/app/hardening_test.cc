// Hostile input through the `hitf` binary: each reproduction exits 2 with one line naming the file,
// the field and the reason (or is answered line by line in --jsonl), writes nothing it should not,
// and leaves earlier data as it was.
#include <signal.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <functional>

#include <gtest/gtest.h>
#include <sqlite3.h>

#include "common/common.h"
#include "memory/memory.h"
#include "tests/app/cli_helpers.h"

namespace hitf {
namespace {

// exit 2 and exactly one line of output that holds `expect`
void ExpectOneLineError(const std::string& args, const std::string& expect) {
  const RunResult r = RunHitf(args);
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output.substr(0, 1000);
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << args << "\n" << r.output.substr(0, 1000);
  EXPECT_NE(r.output.find(expect), std::string::npos) << args << "\n" << r.output.substr(0, 1000);
}

TEST(Hardening, ArgumentEdgeCasesAreUsageErrors) {
  const auto dir = TempDir();
  const std::string out = " --out " + (dir / "out").string();
  ExpectOneLineError("ablation --seeds 4294967297" + out, "--seeds must lie in 1..1000");
  ExpectOneLineError("ablation --seeds 1e3" + out, "--seeds expects an integer");
  ExpectOneLineError("render --seed ' 5'" + out, "--seed expects an integer");
  ExpectOneLineError("render --seed +5" + out, "--seed expects an integer");
  ExpectOneLineError("render --seed 99999999999999999999" + out, "--seed expects an integer");
  ExpectOneLineError("render --objects ,,," + out, "--objects has an empty item");
  ExpectOneLineError("render --objects pen_blue_plastic,,mug_white_ceramic" + out, "--objects has an empty item");
  ExpectOneLineError("ablation --configs S1, " + out, "--configs has an empty item");
  ExpectOneLineError("objects extra", "unexpected argument 'extra'");
  ExpectOneLineError("scenes extra", "unexpected argument 'extra'");
  ExpectOneLineError("place --reasoner-config " + dir.string(), "it is a folder");
  ExpectOneLineError("place --max-input-mb 0", "--max-input-mb must lie in 1..65536");
  ExpectOneLineError("ablation --configs S1,S3,S1" + out, "--configs names 'S1' twice");
  ExpectOneLineError("ablation --seeds 2 --seeds 3" + out, "--seeds is given more than once");
  ExpectOneLineError("render --out ''", "--out needs a non-empty value");
  ExpectOneLineError("place --in " + dir.string(), "cannot read queries: it is a folder");
  ExpectOneLineError("place --jsonl --in " + dir.string(), "cannot read queries: it is a folder");
  EXPECT_EQ(RunHitf("objects extra --help").exit_code, 0) << "help wins over a stray argument";
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

TEST(Hardening, InputCapsAreCheckedAndRaisedByAFlag) {
  const auto dir = TempDir();
  // a 2 MiB query: refused under a 1 MiB cap, answered under the default
  std::string big = kPlaceQuery;
  big.insert(1, "\"padding\": \"" + std::string(2 << 20, 'x') + "\", ");
  std::ofstream(dir / "big.json") << big;
  ExpectOneLineError("place --max-input-mb 1 --in " + (dir / "big.json").string(), "big.json: larger than the input cap of 1 MiB");
  // one line past the cap is answered as an error, and the next line still gets its answer
  std::ofstream(dir / "q.jsonl") << big << "\n" << kPlaceQuery << "\n";
  const RunResult r = RunHitf("place --jsonl --max-input-mb 1 --in " + (dir / "q.jsonl").string());
  EXPECT_EQ(r.exit_code, 2);
  const auto answers = JsonLines(r.output);
  ASSERT_EQ(answers.size(), 2u) << r.output.substr(0, 1000);
  EXPECT_NE(answers[0]["error"].get<std::string>().find("q.jsonl:1: line longer than the input cap"), std::string::npos) << answers[0];
  EXPECT_EQ(answers[1]["location"], "coffee table");
}

TEST(Hardening, ARejectedQueryCreatesNoRecordAndNoCache) {
  const auto dir = TempDir();
  std::ofstream(dir / "noquery.json") << R"({"history": []})";
  ExpectOneLineError("place --backend openai --llm-url http://127.0.0.1:9/v1 --llm-cache " + (dir / "cache.db").string() + " --record " +
                         (dir / "record.jsonl").string() + " --in " + (dir / "noquery.json").string(),
                     "noquery.json: query: missing");
  EXPECT_FALSE(std::filesystem::exists(dir / "cache.db"));
  EXPECT_FALSE(std::filesystem::exists(dir / "record.jsonl"));
  // ... but a file that could never be made is refused at the start, before anything is paid for
  std::ofstream(dir / "q.json") << kPlaceQuery;
  ExpectOneLineError("place --record " + (dir / "missing" / "record.jsonl").string() + " --in " + (dir / "q.json").string(),
                     "the folder for a record file does not exist");
  ExpectOneLineError("place --backend openai --llm-url http://127.0.0.1:9/v1 --llm-cache " + (dir / "missing" / "c.db").string() +
                         " --in " + (dir / "q.json").string(),
                     "the folder for a response cache does not exist");
}

TEST(Hardening, TheLlmUrlIsHttpOrHttpsWithoutCredentials) {
  const auto dir = TempDir();
  std::ofstream(dir / "q.json") << kPlaceQuery;
  const std::string common = " --backend openai --llm-cache " + (dir / "cache.db").string() + " --in " + (dir / "q.json").string();
  ExpectOneLineError("place --llm-url file:///etc/passwd" + common, "llm.base_url: scheme 'file' is not allowed (only http and https)");
  ExpectOneLineError("place --llm-url ftp://127.0.0.1/v1" + common, "scheme 'ftp' is not allowed");
  ExpectOneLineError("place --llm-url 'http://127.0.0.1:9/v1?api_key=K'" + common, "a query or fragment is refused");
  const RunResult bad = RunHitf("place --llm-url 'http://u:PW-secret@h:99999999/v1'" + common);
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_EQ(bad.output.find("PW-secret"), std::string::npos) << "a URL that does not parse is not echoed either: " << bad.output;
  const RunResult r = RunHitf("place --llm-url http://someone:PW-secret@127.0.0.1:9/v1" + common);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("credentials in the URL are refused"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("HITF_LLM_API_KEY"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("PW-secret"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "cache.db")) << "the password never reaches the cache";
}

TEST(Hardening, AStoreHeldByAnotherWriterIsBusyNotBadInput) {
  const auto dir = TempDir();
  const auto db = dir / "busy.db";
  {
    memory::Store s = memory::Store::Open(db);
    s.AddUser({"alice", "Alice"});
  }
  // another program holds the write lock past hitf's busy timeout (5 s)
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &raw), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(raw, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr), SQLITE_OK);
  const RunResult r = RunHitf("db --db " + db.string() + " forget alice");
  sqlite3_exec(raw, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(raw);
  EXPECT_EQ(r.exit_code, 5) << "a concurrency conflict has its own exit code, not bad input's 2: " << r.output;
  EXPECT_NE(r.output.find("another process is writing the database"), std::string::npos) << r.output;
  memory::Store s = memory::Store::Open(db);
  EXPECT_TRUE(s.FindUser("alice").has_value()) << "nothing was lost";
}

TEST(Hardening, InvalidUtf8IdsInAForeignStorePrintAsJson) {
  const auto dir = TempDir();
  const auto db = dir / "h.db";
  {
    memory::Store s = memory::Store::Open(db);
    s.AddUser({"alice", "Alice"});
  }
  // an id the store API refuses, written by another program
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &raw), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(raw,
                         "INSERT INTO users (user_id, display_name, created_unix_s, consent_history, consent_biometric) "
                         "VALUES (CAST(X'75FF' AS TEXT), CAST(X'C3' AS TEXT), 1, 1, 0)",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(raw);
  RunResult r = RunHitf("db --db " + db.string() + " users --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto users = nlohmann::json::parse(r.output);
  ASSERT_EQ(users.size(), 2u);
  EXPECT_EQ(users[1]["user_id"], "u\xef\xbf\xbd");
  r = RunHitf("db --db " + db.string() + " freq \"$(printf 'u\\377')\" --json");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NO_THROW(static_cast<void>(nlohmann::json::parse(r.output).is_object())) << r.output;
}

TEST(Hardening, RenderWritesWholeFoldersOrNothing) {
  const auto dir = TempDir();
  std::filesystem::create_directories(dir / "mine");
  std::ofstream(dir / "mine" / "notes.txt") << "mine";
  ExpectOneLineError("render --out " + (dir / "mine").string(), "is a folder with other files in it and no .hitf-output.json");
  EXPECT_TRUE(std::filesystem::exists(dir / "mine" / "notes.txt"));
  // a camera that does not exist: nothing is written
  const RunResult r = RunHitf("render --camera nosuch --out " + (dir / "frames").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_FALSE(std::filesystem::exists(dir / "frames"));
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << "left behind: " << e.path();
  }
}

// a copy of the WordNet folder in `dir` whose `file` is `damage`(its text); the other files linked
std::filesystem::path DamagedWordNet(const std::filesystem::path& dir, const std::string& file,
                                     const std::function<std::string(std::string)>& damage) {
  const std::filesystem::path source = "/usr/share/wordnet", copy = dir / ("wn_" + file);
  std::filesystem::create_directories(copy);
  for (const auto& e : std::filesystem::directory_iterator(source)) {
    if (e.path().filename() != file) std::filesystem::create_symlink(e.path(), copy / e.path().filename());
  }
  std::ifstream in(source / file, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  std::ofstream(copy / file, std::ios::binary) << damage(text);
  return copy;
}

TEST(Hardening, ADamagedWordNetIsAOneLineErrorNamingTheFile) {
  const auto dir = TempDir();
  std::ofstream(dir / "q.json") << kPlaceQuery;
  const std::string place = "place --in " + (dir / "q.json").string();
  struct Case {
    std::string file;
    std::function<std::string(std::string)> damage;
    std::string expect;
  };
  const std::vector<Case> cases = {
      // a wrong pointer count and an 11-digit offset (libwordnet crashed on it)
      {"index.noun",
       [](std::string t) {
         const size_t at = t.find("\nbanana n ") + 1, end = t.find('\n', at);
         return t.replace(at, end - at, "banana n 2 1 @ 2 0 99999999999 00000001  ");
       },
       "index.noun: line "},
      // random bytes in the middle (libwordnet exited 255 without a word)
      {"data.noun",
       [](std::string t) {
         uint32_t x = 12345;
         for (size_t k = t.size() / 2; k < t.size() / 2 + 4096; ++k) t[k] = char((x = x * 1103515245u + 12345u) >> 24);
         return t;
       },
       "data.noun"},
      // truncated (the answers changed silently)
      {"data.noun", [](std::string t) { return t.substr(0, t.rfind('\n', t.size() / 2) + 1); }, "data.noun"},
  };
  for (const Case& c : cases) {
    const auto folder = DamagedWordNet(dir / std::to_string(&c - cases.data()), c.file, c.damage);
    setenv("WNSEARCHDIR", folder.c_str(), 1);
    ExpectOneLineError(place, c.expect);
    unsetenv("WNSEARCHDIR");
  }
  // the intact database still answers
  const RunResult ok = RunHitf(place);
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
}

TEST(Hardening, AnMjcfThatIsADeviceIsRefusedBeforeItIsRead) {
  const auto dir = TempDir();
  auto manifest = ReadJsonFile(DataRoot() / "scenes" / "desk_default.json");
  manifest["mjcf"] = "/dev/zero";
  std::ofstream(dir / "zero.json") << manifest.dump();
  ExpectOneLineError("render --scene " + (dir / "zero.json").string() + " --out " + (dir / "r").string(), "/dev/zero: not a regular file");
  EXPECT_FALSE(std::filesystem::exists(dir / "r"));
}

TEST(Hardening, NoCommandReplacesAFolderHoldingItsInputOrOneItDidNotWrite) {
  const auto dir = TempDir();
  const auto rd = dir / "rd";
  ASSERT_EQ(RunHitf("render --out " + rd.string()).exit_code, 0);
  std::filesystem::copy_file(DataRoot() / "scenes" / "desk_default.json", rd / "myscene.json");
  // rd is a render's own folder, yet it holds the scene to render: refused, the scene kept
  const std::string mjcf = (DataRoot() / "scenes" / "mjcf" / "desk_default.xml").string();
  auto scene = ReadJsonFile(rd / "myscene.json");
  scene["mjcf"] = mjcf;
  std::ofstream(rd / "myscene.json") << scene.dump();
  ExpectOneLineError("render --scene " + (rd / "myscene.json").string() + " --out " + rd.string(), "lies inside the output folder");
  EXPECT_TRUE(std::filesystem::exists(rd / "myscene.json"));
  // a file named run.json does not make a folder hitf's
  std::filesystem::create_directories(dir / "notes");
  std::ofstream(dir / "notes" / "run.json") << "{}";
  ExpectOneLineError("ablation --quick --no-plots --out " + (dir / "notes").string(), "no .hitf-output.json");
  EXPECT_TRUE(std::filesystem::exists(dir / "notes" / "run.json"));
  // nor is a render's folder replaced by another command's output
  ExpectOneLineError("ablation --quick --no-plots --out " + rd.string(), "holds the output of hitf render");
}

TEST(Hardening, APolicysDetachedChildDoesNotOutliveHitf) {
  const auto dir = TempDir();
  std::ofstream(dir / "q.json") << kPlaceQuery;
  // the policy starts a child in a session of its own (out of reach of its process group), which
  // writes its process id and sleeps
  const std::string pid_file = (dir / "child.pid").string();
  std::ofstream(dir / "policy.sh") << "setsid sh -c 'echo $$ > " << pid_file << ".tmp; mv " << pid_file << ".tmp " << pid_file
                                   << "; exec sleep 300' &\n"
                                      "while [ ! -s " << pid_file << " ]; do sleep 0.01; done\n"
                                      "read hello\n"
                                      "echo '{\"protocol\":\"hitf-policy\",\"version\":1}'\n"
                                      "while read q; do echo '{\"location\": \"coffee table\"}'; done\n";
  const RunResult r = RunHitf("place --backend exec --policy-cmd 'sh " + (dir / "policy.sh").string() + "' --in " + (dir / "q.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  pid_t child = 0;
  for (int i = 0; i < 50 && child == 0; ++i) {
    std::ifstream(dir / "child.pid") >> child;
    if (child == 0) usleep(20000);
  }
  ASSERT_GT(child, 0) << "the policy's child never ran";
  bool gone = false;
  for (int i = 0; i < 50 && !gone; ++i) {
    std::ifstream stat("/proc/" + std::to_string(child) + "/stat");
    std::string line;
    gone = !std::getline(stat, line) || line.find(") Z ") != std::string::npos;
    if (!gone) usleep(20000);
  }
  EXPECT_TRUE(gone) << "the policy's setsid child (process " << child << ") outlived hitf";
  if (!gone) kill(child, SIGKILL);
}

TEST(Hardening, AVideoIsNotWrittenThroughALink) {
  const auto dir = TempDir();
  std::ofstream(dir / "victim.txt") << "keep me";
  std::filesystem::create_symlink(dir / "victim.txt", dir / "link.mp4");
  ExpectOneLineError("pick-place --objects cup_white_ceramic --seed 3 --object cup_white_ceramic --target 0.2,0.1 --video " +
                         (dir / "link.mp4").string(),
                     "is a link");
  std::ifstream in(dir / "victim.txt");
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "keep me");
  // an unwritable place is one line from hitf, not a screen of the video library's
  ExpectOneLineError("pick-place --objects cup_white_ceramic --seed 3 --object cup_white_ceramic --target 0.2,0.1 --video " +
                         (dir / "no_such_folder" / "v.mp4").string(),
                     "the folder for a video does not exist");
}

}  // namespace
}  // namespace hitf
