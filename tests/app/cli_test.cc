// End-to-end tests of the `hitf` binary: exit codes, one-line errors, files written.
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <sqlite3.h>

#include "tests/app/cli_helpers.h"
#include "common/common.h"
#include "memory/memory.h"

namespace hitf {
namespace {

TEST(Cli, HelpWorksForTheToolAndEverySubcommand) {
  const RunResult top = RunHitf("--help");
  EXPECT_EQ(top.exit_code, 0);
  for (const char* sub : {"render", "objects", "scenes", "db", "place"}) {
    EXPECT_NE(top.output.find(sub), std::string::npos) << sub;
    const RunResult r = RunHitf(std::string(sub) + " --help");
    EXPECT_EQ(r.exit_code, 0) << sub;
    EXPECT_NE(r.output.find("usage: hitf " + std::string(sub)), std::string::npos) << r.output;
  }
  EXPECT_EQ(RunHitf("frobnicate").exit_code, 2);
}

TEST(Cli, RenderWritesEveryFile) {
  const auto out = TempDir() / "render";
  const RunResult r = RunHitf("render --scene desk_default --camera desk_rgbd --lighting dim --seed 3 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"rgb.png", "depth.png", "depth.npy", "seg.png", "seg.json", "camera.json", "render.json"}) {
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  }
  const auto info = ReadJsonFile(out / "render.json");
  EXPECT_EQ(info["lighting"], "dim");
  EXPECT_EQ(info["seed"], 3);
  EXPECT_FALSE(info["gl_description"].get<std::string>().empty());
  EXPECT_EQ(info["objects"].size(), 10u);
  const auto seg = ReadJsonFile(out / "seg.json");
  for (const auto& o : info["objects"]) {
    EXPECT_TRUE(seg["pixels"].contains(o["name"].get<std::string>())) << o["name"];
  }
  const auto cam = ReadJsonFile(out / "camera.json");
  EXPECT_EQ(cam["width"], 640);
  EXPECT_EQ(cam["T_world_cam"].size(), 4u);
}

// each bad input exits 2 with one line that names the problem
struct BadCase {
  std::string args, expected;
};

// each case exits 2 with a short message holding its expected text
void ExpectEachExitsTwoNamingTheProblem(const std::vector<BadCase>& cases) {
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args);
    const RunResult r = RunHitf(c.args);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(c.expected), std::string::npos) << r.output;
    EXPECT_LE(std::count(r.output.begin(), r.output.end(), '\n'), 3) << "errors are short: " << r.output;
  }
}

TEST(Cli, RenderBadInputExitsTwoNamingTheProblem) {
  const auto dir = TempDir();
  std::ofstream(dir / "broken.xml") << "<mujoco>\n<worldbody>\n<geom type=\"box\"\n</mujoco>\n";
  std::ofstream(dir / "broken.json") << "{\"name\": \"x\",\n \"mjcf\": }\n";
  const std::string out = " --out " + (dir / "out").string();
  const std::vector<BadCase> cases = {
      {"render --scene no_such_scene" + out, "unknown scene"},
      {"render --camera ceiling" + out, "unknown camera 'ceiling'"},
      {"render --lighting disco" + out, "unknown lighting preset 'disco'"},
      {"render --scene " + (dir / "missing.json").string() + out, "no such file"},
      {"render --scene " + (dir / "broken.xml").string() + out, "MJCF error"},
      {"render --scene " + (dir / "broken.json").string() + out, "malformed JSON at line 2"},
      {"render --objects teapot" + out, "unknown object 'teapot'"},
      {"render --seed minus-one" + out, "--seed expects an integer"},
      {"render --gl vulkan" + out, "unknown GL backend 'vulkan'"},
      {"render --scene desk_default", "missing required option --out"},
      {"render --bogus 1" + out, "unknown option --bogus"},
  };
  ExpectEachExitsTwoNamingTheProblem(cases);
  EXPECT_FALSE(std::filesystem::exists(dir / "out")) << "nothing is written on bad input";
}

TEST(Cli, ObjectsAndScenesList) {
  const RunResult objects = RunHitf("objects --json");
  ASSERT_EQ(objects.exit_code, 0) << objects.output;
  const auto list = nlohmann::json::parse(objects.output);
  EXPECT_GE(list.size(), 40u);
  for (const auto& o : list) {
    for (const char* key : {"name", "category", "color", "shape", "material", "function", "size_m", "mass_kg"}) {
      EXPECT_TRUE(o.contains(key)) << key;
    }
  }
  const RunResult table = RunHitf("objects");
  EXPECT_EQ(table.exit_code, 0);
  EXPECT_NE(table.output.find("perfume_pink_glass"), std::string::npos);
  const RunResult scenes = RunHitf("scenes --json");
  ASSERT_EQ(scenes.exit_code, 0) << scenes.output;
  EXPECT_EQ(nlohmann::json::parse(scenes.output)[0]["name"], "desk_default");
  EXPECT_EQ(nlohmann::json::parse(scenes.output)[0]["letter_to_coord"].size(), 9u);
}

std::string Bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(Cli, DbInspectsAndForgetsUsers) {
  const auto dir = TempDir();
  const std::string db = (dir / "h.db").string();
  const RunResult init = RunHitf("db --db " + db + " init");
  ASSERT_EQ(init.exit_code, 0) << init.output;
  {
    memory::Store s = memory::Store::Open(db);
    s.AddUser({"alice", "Alice"});
    for (const char* regions : {"AB", "AB", "CB"}) {
      memory::Record r;
      r.user_id = "alice";
      r.timestamp_unix_s = 1.7e9;
      for (int i = 0; i < 2; ++i) r.items.push_back({"obj" + std::to_string(i), {{"color", "red"}}, 0, 0, 0.75, regions[i]});
      s.AddRecord(r);
    }
  }
  const RunResult users = RunHitf("db --db " + db + " users --json");
  ASSERT_EQ(users.exit_code, 0) << users.output;
  EXPECT_EQ(nlohmann::json::parse(users.output)[0]["user_id"], "alice");
  const RunResult freq = RunHitf("db --db " + db + " freq alice --json");
  ASSERT_EQ(freq.exit_code, 0) << freq.output;
  const auto f = nlohmann::json::parse(freq.output);
  EXPECT_EQ(f["obj0"]["argmax"], "A");
  EXPECT_EQ(f["obj1"]["argmax"], "B");
  EXPECT_EQ(f["obj1"]["regions"][0]["count"], 3);
  {
    memory::Store s = memory::Store::Open(db);
    memory::Record rating;
    rating.user_id = "alice";
    rating.action_type = memory::ActionType::kRating;
    rating.status = "4";
    s.AddRecord(rating);
  }
  const RunResult history = RunHitf("db --db " + db + " history alice --json");
  ASSERT_EQ(history.exit_code, 0) << history.output;
  const auto h = nlohmann::json::parse(history.output);
  ASSERT_EQ(h.size(), 3u) << "history lists the scene snapshots only";
  for (const auto& r : h) EXPECT_EQ(r["action_type"], "scene_snapshot");
  EXPECT_EQ(h[2]["items"][0]["region"], "C");
  const RunResult text = RunHitf("db --db " + db + " history alice");
  EXPECT_NE(text.output.find("3 snapshots"), std::string::npos) << text.output;
  const RunResult exported = RunHitf("db --db " + db + " export alice --json");
  ASSERT_EQ(exported.exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(exported.output)["records"].size(), 4u) << "export holds every record";
  const RunResult stats = RunHitf("db --db " + db + " stats --json");
  EXPECT_EQ(nlohmann::json::parse(stats.output)["items"], 6);

  // bad input: exit 2, one line, and the file is untouched
  const std::string before = Bytes(db);
  for (const auto& [args, expected] : std::vector<std::pair<std::string, std::string>>{
           {"history bob", "no user 'bob'"},
           {"forget bob", "no user 'bob'"},
           {"freq", "freq needs exactly one USER"},
           {"dance", "unknown action 'dance'"}}) {
    const RunResult r = RunHitf("db --db " + db + " " + args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one line: " << r.output;
  }
  EXPECT_EQ(Bytes(db), before);

  const RunResult forget = RunHitf("db --db " + db + " forget alice");
  ASSERT_EQ(forget.exit_code, 0) << forget.output;
  EXPECT_EQ(nlohmann::json::parse(RunHitf("db --db " + db + " users --json").output).size(), 0u);
}

TEST(Cli, DbRefusesBadFilesWithoutChangingThem) {
  const auto dir = TempDir();
  std::ofstream(dir / "text.db") << "not a database at all";
  const std::string text_before = Bytes(dir / "text.db");
  for (const char* action : {"users", "forget alice", "init"}) {
    const RunResult r = RunHitf("db --db " + (dir / "text.db").string() + " " + action);
    EXPECT_EQ(r.exit_code, 2) << action << ": " << r.output;
    EXPECT_NE(r.output.find("not a database"), std::string::npos) << r.output;
  }
  EXPECT_EQ(Bytes(dir / "text.db"), text_before);

  // a store written by a newer build
  ASSERT_EQ(RunHitf("db --db " + (dir / "newer.db").string() + " init").exit_code, 0);
  sqlite3* h = nullptr;
  sqlite3_open((dir / "newer.db").string().c_str(), &h);
  sqlite3_exec(h, "PRAGMA user_version = 42", nullptr, nullptr, nullptr);
  sqlite3_close(h);
  const std::string newer_before = Bytes(dir / "newer.db");
  for (const char* action : {"stats", "forget alice", "init"}) {
    const RunResult r = RunHitf("db --db " + (dir / "newer.db").string() + " " + action);
    EXPECT_EQ(r.exit_code, 2) << action << ": " << r.output;
    EXPECT_NE(r.output.find("schema version 42 is newer"), std::string::npos) << r.output;
  }
  EXPECT_EQ(Bytes(dir / "newer.db"), newer_before);

  // an empty file is not a store: forget refuses it and leaves it empty
  std::ofstream(dir / "empty.db").close();
  const RunResult empty = RunHitf("db --db " + (dir / "empty.db").string() + " forget alice");
  EXPECT_EQ(empty.exit_code, 2) << empty.output;
  EXPECT_NE(empty.output.find("not initialised"), std::string::npos) << empty.output;
  EXPECT_EQ(std::filesystem::file_size(dir / "empty.db"), 0u);

  const RunResult missing = RunHitf("db --db " + (dir / "absent.db").string() + " users");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.output.find("no such database"), std::string::npos) << missing.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "absent.db"));
}

TEST(Cli, PlaceAnswersAQueryAndRecordsItForReplay) {
  const auto dir = TempDir();
  std::ofstream(dir / "q.json") << kPlaceQuery;
  const auto record = dir / "record.jsonl";
  RunResult r = RunHitf("place --in " + (dir / "q.json").string() + " --record " + record.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto answers = JsonLines(r.output);
  ASSERT_EQ(answers.size(), 1u) << r.output;
  EXPECT_EQ(answers[0]["location"], "coffee table");
  EXPECT_EQ(answers[0]["next_to"], "apple");  // the fruit closest to an orange, at that location
  EXPECT_EQ(answers[0]["backend"], "embedded");
  EXPECT_EQ(answers[0]["fallback"], false);
  EXPECT_EQ(answers[0]["id"], "q1");
  EXPECT_TRUE(answers[0]["latency_ms"].is_number());
  // the recorded answer replays to the same decision, with no fallback
  r = RunHitf("place --backend replay --no-fallback --replay " + record.string() + " --in " + (dir / "q.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  answers = JsonLines(r.output);
  ASSERT_EQ(answers.size(), 1u) << r.output;
  EXPECT_EQ(answers[0]["backend"], "replay");
  EXPECT_EQ(answers[0]["location"], "coffee table");
  EXPECT_EQ(answers[0]["next_to"], "apple");
  // S2 sees no history, and the desk is empty: there is nothing to decide from, and the answer says so
  r = RunHitf("place --backend replay --no-fallback --config S2 --replay " + record.string() + " --in " + (dir / "q.json").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  answers = JsonLines(r.output);
  ASSERT_EQ(answers.size(), 1u);
  EXPECT_NE(answers[0]["error"].get<std::string>().find("no evidence"), std::string::npos) << answers[0];  // S2 sees no history
}

TEST(Cli, PlaceJsonlAnswersEveryLineAndReportsBadOnesByLine) {
  const auto dir = TempDir();
  std::ofstream(dir / "q.jsonl") << kPlaceQuery << "\n"
                                 << "{\"query\": {\"name\": \"x\"}, \"history\": [{\"object\": \"a\"}]}\n"
                                 << "not json\n"
                                 << kPlaceQuery << "\n";
  const RunResult r = RunHitf("place --jsonl --in " + (dir / "q.jsonl").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  const auto answers = JsonLines(r.output);
  ASSERT_EQ(answers.size(), 4u) << r.output;
  EXPECT_EQ(answers[0]["location"], "coffee table");
  EXPECT_EQ(answers[1]["line"], 2);
  EXPECT_NE(answers[1]["error"].get<std::string>().find("q.jsonl:2: history[0].location"), std::string::npos) << answers[1];
  EXPECT_NE(answers[2]["error"].get<std::string>().find("q.jsonl:3: malformed JSON"), std::string::npos) << answers[2];
  EXPECT_EQ(answers[3]["location"], "coffee table");
  EXPECT_EQ(answers[3]["line"], 4);
}

TEST(Cli, PlaceJsonlSurvivesHostileLines) {
  // a 60,000-deep "id", a number beyond double, a raw 0xff byte: each is answered by line, and
  // the good line after them too
  const auto dir = TempDir();
  std::string deep = "{\"id\": " + std::string(60000, '[') + std::string(60000, ']') + ", \"query\": {\"name\": \"x\"}}";
  std::ofstream(dir / "q.jsonl", std::ios::binary) << deep << "\n"
                                                   << R"({"query": {"name": "x"}, "user_id": 1e400})" << "\n"
                                                   << "{\"query\": {\"name\": \"x\xff\"}}\n"
                                                   << kPlaceQuery << "\n";
  const RunResult r = RunHitf("place --jsonl --in " + (dir / "q.jsonl").string());
  EXPECT_EQ(r.exit_code, 2) << r.output.substr(0, 2000);
  const auto answers = JsonLines(r.output);
  ASSERT_EQ(answers.size(), 4u) << r.output.substr(0, 2000);
  EXPECT_NE(answers[0]["error"].get<std::string>().find("q.jsonl:1: malformed JSON: nested deeper than 64 levels"), std::string::npos)
      << answers[0];
  EXPECT_NE(answers[1]["error"].get<std::string>().find("q.jsonl:2: malformed JSON: a number is out of range"), std::string::npos)
      << answers[1];
  EXPECT_NE(answers[2]["error"].get<std::string>().find("q.jsonl:3: malformed JSON"), std::string::npos) << answers[2];
  EXPECT_EQ(answers[3]["location"], "coffee table");
  // one document: exit 2 with one line
  std::ofstream(dir / "deep.json") << deep;
  const RunResult one = RunHitf("place --in " + (dir / "deep.json").string());
  EXPECT_EQ(one.exit_code, 2);
  EXPECT_NE(one.output.find("deep.json:1: malformed JSON: nested deeper than 64 levels"), std::string::npos) << one.output.substr(0, 500);
}

TEST(Cli, PlaceBadInputExitsTwoNamingTheProblem) {
  const auto dir = TempDir();
  std::ofstream(dir / "bad.json") << "{\n  \"query\": {\"name\": \"x\"},\n  \"history\": [\n}";
  RunResult r = RunHitf("place --in " + (dir / "bad.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("bad.json:4: malformed JSON"), std::string::npos) << r.output;
  std::ofstream(dir / "noquery.json") << R"({"history": []})";
  r = RunHitf("place --in " + (dir / "noquery.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("noquery.json: query: missing"), std::string::npos) << r.output;
  r = RunHitf("place --backend nope --in " + (dir / "noquery.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("valid: embedded, openai, replay"), std::string::npos) << r.output;
  r = RunHitf("place --config S4 --in " + (dir / "noquery.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("S4"), std::string::npos) << r.output;
  r = RunHitf("place --backend replay --replay " + (dir / "missing.jsonl").string() + " --in " + (dir / "noquery.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("missing.jsonl"), std::string::npos) << r.output;
  r = RunHitf("place --in " + (dir / "nothere.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("nothere.json"), std::string::npos) << r.output;
}

TEST(Cli, PlaceWithAnUnreachableLlmFallsBackAndSaysWhy) {
  const auto dir = TempDir();
  std::ofstream(dir / "q.json") << kPlaceQuery;
  std::ofstream(dir / "llm.json") << R"({"llm": {"total_budget_s": 0.5, "connect_timeout_s": 0.2, "max_attempts": 2}})";
  const auto record = dir / "record.jsonl";
  const RunResult r = RunHitf("place --backend openai --llm-url http://127.0.0.1:9/v1 --reasoner-config " + (dir / "llm.json").string() +
                              " --record " + record.string() + " --in " + (dir / "q.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto answers = JsonLines(r.output);
  ASSERT_EQ(answers.size(), 1u) << r.output;
  EXPECT_EQ(answers[0]["fallback"], true);
  EXPECT_EQ(answers[0]["backend"], "embedded");
  EXPECT_NE(answers[0]["fallback_reason"].get<std::string>().find("openai: llm"), std::string::npos) << answers[0];
  EXPECT_EQ(answers[0]["location"], "coffee table");
  // the embedded answer of a fallback is not recorded as the model's (nor is an empty file left)
  EXPECT_FALSE(std::filesystem::exists(record));
}

TEST(Cli, PickPlaceMovesAnObjectByTheArmAndWritesItsVideo) {
  const auto dir = TempDir();
  const auto video = dir / "pick.mp4";
  const RunResult r = RunHitf("pick-place --objects cup_white_ceramic,book_red_paper --seed 3 --object cup_white_ceramic"
                              " --target 0.2,0.1,30 --json --video " + video.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output.substr(r.output.find('{')));
  EXPECT_EQ(j["status"], "placed");
  EXPECT_EQ(j["executor"], "arm");
  EXPECT_EQ(j["grasp"], "pinch");
  EXPECT_LT(j["position_error_mm"].get<double>(), 10);
  EXPECT_GT(j["sim_time_s"].get<double>(), 1.0);
  EXPECT_GT(std::filesystem::file_size(video), 10000u) << "an MP4 of the overview camera";
  // a target off the desk: another outcome, exit 4
  const RunResult off = RunHitf("pick-place --objects cup_white_ceramic --seed 3 --object cup_white_ceramic --target 0.9,0 --json");
  EXPECT_EQ(off.exit_code, 4) << off.output;
  EXPECT_NE(off.output.find("off_desk"), std::string::npos) << off.output;
}

TEST(Cli, ArmCommandsRefuseBadInputNamingTheProblem) {
  const std::vector<BadCase> cases = {
      {"pick-place --object cup_white_ceramic --target 0.1", "--target: expected 2 to 3"},
      {"pick-place --object cup_white_ceramic --target 0.1,north", "'north' is not a number"},
      {"pick-place --object teapot --target 0.1,0.1", "no object 'teapot'"},
      {"pick-place --object cup_white_ceramic --target 0.1,0.1 --grasp magnet", "unknown grasp 'magnet'"},
      {"pick-place --object cup_white_ceramic --target 0.1,0.1 --planner Teleport", "unknown planner 'Teleport'"},
      {"pick-place --object cup_white_ceramic --target 0.1,0.1 --executor crane", "unknown executor backend 'crane'"},
      {"pick-place --target 0.1,0.1", "missing required option --object"},
      {"calibrate --poses 2", "--poses"},
      {"calibrate --noise-mm -1", "--noise-mm"},
      {"arm-eval --targets 0 --out /tmp/never", "targets"},
      {"arm-eval --poses guessed --out /tmp/never", "poses"},
  };
  ExpectEachExitsTwoNamingTheProblem(cases);
}

}  // namespace
}  // namespace hitf
