// The harness: the rater, user and episode files (the shipped ones and bad ones), a determinism
// check of a small episode, and a --quick ablation end to end through the CLI.
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <fstream>

#include <gtest/gtest.h>

#include "harness/users.h"
#include "harness/scripts.h"
#include "harness/rater.h"
#include "harness/episode.h"
#include "tests/harness/run_command.h"
#include "tests/harness/two_users.h"

#include "tests/test_files.h"

namespace hitf::harness {
namespace {

std::filesystem::path TempDir() { return testing_files::TestTempDir("harness"); }

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

UserProfile Grace() { return UserProfile::FromJsonFile(DataRoot() / "scenes" / "users" / "dev" / "grace.json"); }

TEST(Rater, MapsGridDistanceToLikert) {
  EXPECT_EQ(RegionDistance('A', 'A'), 0);
  EXPECT_EQ(RegionDistance('A', 'B'), 1);
  EXPECT_EQ(RegionDistance('A', 'E'), 2);
  EXPECT_EQ(RegionDistance('A', 'F'), 3);
  EXPECT_EQ(RegionDistance('A', 'I'), 4);
  EXPECT_EQ(RegionDistance('G', 'C'), 4);
  const auto library = sim::ObjectLibrary::LoadDefault();
  const auto grace = Grace();
  const auto& pen = library.Get("pen_blue_plastic");  // grace: pens at A
  auto at = [](char region) {
    sim::ObjectState s;
    s.on_desk = true;
    s.upright = true;
    s.region = region;
    return s;
  };
  EXPECT_EQ(Rate(grace, pen, at('A'), true).likert, 5);
  EXPECT_EQ(Rate(grace, pen, at('B'), true).likert, 4);
  EXPECT_EQ(Rate(grace, pen, at('E'), true).likert, 2);
  EXPECT_EQ(Rate(grace, pen, at('F'), true).likert, 1);
  EXPECT_EQ(Rate(grace, pen, at('I'), true).likert, 1);
  EXPECT_EQ(Rate(grace, pen, at('A'), false).likert, 1);  // not placed
  auto fallen = at('A');
  fallen.upright = false;
  EXPECT_EQ(Rate(grace, pen, fallen, true).likert, 1);
  sim::ObjectState off;
  EXPECT_EQ(Rate(grace, pen, off, true).likert, 1);
  EXPECT_EQ(Rate(grace, pen, off, true).reason, "left the desk");
  // the rules' order matters: a metal pen is a pen first, a red metal lipstick is metal first
  EXPECT_EQ(grace.PreferredRegion(library.Get("pen_black_metal")), 'A');
  EXPECT_EQ(grace.PreferredRegion(library.Get("lipstick_red_metal")), 'C');
  EXPECT_EQ(grace.PreferredRegion(library.Get("book_red_paper")), 'G');
  EXPECT_EQ(grace.PreferredRegion(library.Get("mug_green_ceramic")), 'E');
}

TEST(Rater, UniformlyRandomPlacementScoresAbout54Percent) {
  const auto library = sim::ObjectLibrary::LoadDefault();
  UserProfile u = Grace();
  double sum = 0;
  int n = 0;
  for (char preferred = 'A'; preferred <= 'I'; ++preferred) {
    u.rules = {{{}, preferred}};
    for (char rest = 'A'; rest <= 'I'; ++rest) {
      sim::ObjectState s;
      s.on_desk = s.upright = true;
      s.region = rest;
      sum += Rate(u, library.Get("cup_white_ceramic"), s, true).likert;
      ++n;
    }
  }
  EXPECT_NEAR(100 * sum / n / 5, 53.6, 0.1);
}

TEST(Users, TheShippedSetLoadsWithDifferentLogicsInDevAndTestSplits) {
  const auto users = LoadUsers(DataRoot() / "scenes" / "users");
  EXPECT_GE(users.size(), 16u);
  std::map<std::string, int> per_split;
  for (const auto& [_, u] : users) ++per_split[u.split];
  EXPECT_GE(per_split["test"], 6);
  EXPECT_GE(per_split["dev"], 6);
  EXPECT_EQ(per_split.count(""), 0u);  // every shipped user is in a split
  EXPECT_EQ(LoadUsers(DataRoot() / "scenes" / "users" / "test").size(), size_t(per_split["test"]));
  const auto library = sim::ObjectLibrary::LoadDefault();
  // every two users disagree on where some library object goes
  for (const auto& [a, ua] : users) {
    for (const auto& [b, ub] : users) {
      if (a >= b) continue;
      int differ = 0;
      for (const auto& o : library.objects()) differ += ua.PreferredRegion(o) != ub.PreferredRegion(o);
      EXPECT_GT(differ, 5) << a << " vs " << b;
    }
  }
}

TEST(Users, BadProfilesNameTheFileAndField) {
  const auto dir = TempDir();
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  auto f = write("a.json", R"({"user_id": "x", "rules": [{"when": {"colour": "red"}, "region": "A"}, {"when": {}, "region": "E"}]})");
  EXPECT_NE(ErrorOf([&] { UserProfile::FromJsonFile(f); }).find("rules[0].when.colour: unknown attribute (valid: category, color"),
            std::string::npos)
      << ErrorOf([&] { UserProfile::FromJsonFile(f); });
  f = write("b.json", R"({"user_id": "x", "rules": [{"when": {}, "region": "J"}]})");
  EXPECT_NE(ErrorOf([&] { UserProfile::FromJsonFile(f); }).find("rules[0].region"), std::string::npos);
  f = write("c.json", R"({"user_id": "x", "rules": [{"when": {"color": "red"}, "region": "A"}]})");
  EXPECT_NE(ErrorOf([&] { UserProfile::FromJsonFile(f); }).find("last rule must match anything"), std::string::npos);
  f = write("d.json", R"({"user_id": "x", "rulez": []})");
  EXPECT_NE(ErrorOf([&] { UserProfile::FromJsonFile(f); }).find("rulez"), std::string::npos);
  f = write("e.json", R"({"user_id": "x", "rules": [{"when": {}, "region": "E"}],)");
  EXPECT_NE(ErrorOf([&] { UserProfile::FromJsonFile(f); }).find("e.json"), std::string::npos);
  // a user id names files: nothing that could leave the results folder
  f = write("f.json", R"({"user_id": "../../victim", "rules": [{"when": {}, "region": "E"}]})");
  EXPECT_NE(ErrorOf([&] { UserProfile::FromJsonFile(f); }).find("f.json: user_id"), std::string::npos);
}

TEST(Episodes, TheShippedSetLoadsAndBadScriptsNameTheStep) {
  const auto users = LoadUsers(DataRoot() / "scenes" / "users");
  const auto library = sim::ObjectLibrary::LoadDefault();
  const auto episodes = LoadEpisodes(DataRoot() / "scenes" / "episodes", users, library);
  EXPECT_GE(episodes.size(), 20u);
  int multi_user = 0, dim = 0, with_new = 0;
  for (const auto& e : episodes) {
    std::set<std::string> who;
    bool has_dim = false, has_add = false;
    for (const auto& s : e.steps) {
      if (s.kind == StepKind::kArrive) who.insert(s.user);
      has_dim |= s.kind == StepKind::kLighting && s.preset == "dim";
      has_add |= s.kind == StepKind::kAdd;
    }
    multi_user += who.size() > 1;
    dim += has_dim || e.lighting == "dim";
    with_new += has_add;
  }
  EXPECT_GE(multi_user, 4);
  EXPECT_GE(dim, 4);
  EXPECT_GE(with_new, 20);

  const auto dir = TempDir();
  auto error_of = [&](const std::string& steps, const std::string& objects = R"(["cup_white_ceramic"])") {
    std::ofstream(dir / "e.json") << R"({"name": "e", "objects": )" << objects << R"(, "steps": )" << steps << "}";
    return ErrorOf([&] { EpisodeScript::FromJsonFile(dir / "e.json", users, library); });
  };
  EXPECT_NE(error_of(R"([{"do": "arrive", "user": "alice"}, {"do": "dance"}])").find("steps[1]: unknown step 'dance' (valid: arrive"),
            std::string::npos);
  EXPECT_NE(error_of(R"([{"do": "arrive", "user": "zed"}])").find("steps[0]: unknown user 'zed' (valid: alice"), std::string::npos);
  EXPECT_NE(error_of(R"([{"do": "tidy"}])").find("steps[0]: 'tidy' needs a seated user"), std::string::npos);
  EXPECT_NE(error_of(R"([{"do": "add", "object": "cup_white_ceramic"}])").find("already on the desk"), std::string::npos);
  EXPECT_NE(error_of(R"([{"do": "add", "object": "cup_purple_glass"}])").find("unknown object 'cup_purple_glass' (closest: "),
            std::string::npos);
  EXPECT_NE(error_of(R"([{"do": "tidy"}])", R"(["cup_white_ceramic", "cup_white_ceramic"])").find("objects[1]"), std::string::npos);
  EXPECT_NE(error_of(R"([{"do": "scatter", "fraction": 2}])").find("fraction"), std::string::npos);
}

// a short episode: arrange, mess, a new object, tidy
EpisodeScript TinyEpisode(const std::map<std::string, UserProfile>& users, const sim::ObjectLibrary& library) {
  const auto dir = std::filesystem::temp_directory_path() / ("hitf_tiny_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "tiny.json") << R"({"name": "tiny", "seed": 5,
    "objects": ["pen_blue_plastic", "watch_silver_metal", "book_red_paper", "mug_green_ceramic"],
    "steps": [{"do": "arrive", "user": "grace"}, {"do": "arrange"}, {"do": "scatter", "fraction": 0.5},
              {"do": "add", "object": "pen_red_plastic"}, {"do": "tidy"}, {"do": "leave"}]})";
  return EpisodeScript::FromJsonFile(dir / "tiny.json", users, library);
}

TEST(Episode, TheSameSeedGivesTheSameDecisionsAndRatings) {
  const auto users = LoadUsers(DataRoot() / "scenes" / "users");
  const auto library = sim::ObjectLibrary::LoadDefault();
  const auto episode = TinyEpisode(users, library);
  RunOptions o;
  o.config = reasoning::AblationConfig::kS3;
  o.store_dir = TempDir();
  auto run = [&] {
    auto reasoner = reasoning::MakeReasoner({});
    return RunEpisode(episode, users, o, *reasoner, library);
  };
  const auto a = run(), b = run();
  ASSERT_FALSE(a.decisions.empty());
  ASSERT_EQ(a.decisions.size(), b.decisions.size());
  EXPECT_GE(a.snapshots_committed, 1);
  bool saw_new = false;
  for (size_t i = 0; i < a.decisions.size(); ++i) {
    auto ja = a.decisions[i].ToJson(), jb = b.decisions[i].ToJson();
    for (const auto& k : DecisionRow::WallClockFields()) ja.erase(k), jb.erase(k);
    EXPECT_EQ(ja, jb) << i;
    saw_new |= a.decisions[i].is_new && a.decisions[i].object == "pen_red_plastic";
  }
  EXPECT_TRUE(saw_new);  // the added pen is an O_new and goes to the reasoner
  EXPECT_EQ(a.events, b.events);
  // another run seed changes the mess
  o.seed = 1;
  auto reasoner = reasoning::MakeReasoner({});
  const auto c = RunEpisode(episode, users, o, *reasoner, library);
  EXPECT_NE(c.events, a.events);
}

TEST(Ablation, QuickPaperRunWritesTheResultsFolderWithBaselinesAndStrata) {
  const auto dir = TempDir();
  const auto users = TwoUsers(dir / "users");
  const auto out = dir / "results";
  std::string output;
  ASSERT_EQ(RunCommand(std::string(HITF_BINARY) + " ablation --quick --configs S1,S3 --users " + users.string() + " --out " + out.string(), output), 0)
      << output;
  EXPECT_NE(output.find("| S1 |"), std::string::npos) << output;
  EXPECT_NE(output.find("| S3 |"), std::string::npos) << output;
  EXPECT_NE(output.find("baseline `oracle`"), std::string::npos) << output;
  for (const char* f : {"run.json", "decisions.csv", "decisions.jsonl", "summary.json", "summary.md"}) {
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  }
  const auto summary = ReadJsonFile(out / "summary.json");
  EXPECT_EQ(summary["protocol"], "paper");
  EXPECT_EQ(summary["runs"], 6);  // 2 users x 1 trial x 3 configs: S1, S3 (embedded identity), S3_oracle_identity
  // S3 with its own identity beside S3 with the oracle's: who each decision was made for, and the paired gap
  for (const char* c : {"S3", "S3_oracle_identity"}) {
    const auto& id = summary["configs"][c]["identity"];
    EXPECT_EQ(id["backend"], std::string(c) == "S3" ? "embedded" : "oracle") << c;
    EXPECT_GE(id["wrong_user_decisions"].get<int>(), 0);
    EXPECT_LE(id["wrong_user_decisions"].get<int>() + id["unknown_user_decisions"].get<int>(), id["decisions"].get<int>());
  }
  EXPECT_EQ(summary["configs"]["S3_oracle_identity"]["identity"]["wrong_user_decisions"], 0) << "the oracle knows who sits";
  EXPECT_GT(summary["configs"]["S3"]["identity"]["face_frames"].get<int>(), 100);
  EXPECT_TRUE(summary["gaps"].contains("S3_oracle_identity-S3")) << JsonText(summary["gaps"]);
  for (const char* c : {"S1", "S3"}) {
    const auto& cfg = summary["configs"][c];
    const auto& fresh = cfg["new_objects"];
    EXPECT_EQ(fresh["n"].get<int>(), 6) << c;  // 3 new objects per trial, only they are decided
    EXPECT_GE(fresh["satisfaction_pct"].get<double>(), 20.0) << c;
    EXPECT_LE(fresh["satisfaction_pct"].get<double>(), 100.0) << c;
    EXPECT_EQ(cfg["by_stratum"]["inferable"]["n"].get<int>() + cfg["by_stratum"]["not_inferable"]["n"].get<int>(), 6) << c;
    EXPECT_DOUBLE_EQ(cfg["baselines"]["oracle"]["new_objects"]["satisfaction_pct"].get<double>(), 100.0) << c;
    for (const char* b : {"random", "majority"}) EXPECT_EQ(cfg["baselines"][b]["new_objects"]["n"].get<int>(), 6) << c << " " << b;
    // the floor, 16 draws at each of 6 points, near its expectation
    EXPECT_NEAR(cfg["baselines"]["random"]["new_objects"]["satisfaction_pct"].get<double>(),
                cfg["baselines"]["random"]["analytic_pct"].get<double>(), 8.0) << c;
    EXPECT_TRUE(cfg.contains("normalized_score")) << c;
    EXPECT_EQ(cfg["by_split"]["dev"]["new_objects"]["n"].get<int>(), 3) << c;
    EXPECT_EQ(cfg["by_split"]["test"]["new_objects"]["n"].get<int>(), 3) << c;
    EXPECT_EQ(cfg["execution"]["new_objects"]["n"].get<int>(), 6) << c;
    // the desk beside the decision on the same rows: the paired gap is the difference of the means
    const auto& dvd = cfg["execution"]["desk_vs_decision"];
    EXPECT_EQ(dvd["n"].get<int>(), 6) << c;
    EXPECT_DOUBLE_EQ(dvd["decision"]["satisfaction_pct"].get<double>(), fresh["satisfaction_pct"].get<double>()) << c;
    EXPECT_DOUBLE_EQ(dvd["desk"]["satisfaction_pct"].get<double>(), cfg["execution"]["new_objects"]["satisfaction_pct"].get<double>()) << c;
    EXPECT_NEAR(dvd["gap_pct"].get<double>(), dvd["desk"]["satisfaction_pct"].get<double>() - dvd["decision"]["satisfaction_pct"].get<double>(),
                1e-9) << c;
    EXPECT_EQ(cfg["execution"]["by_split"]["dev"]["n"].get<int>() + cfg["execution"]["by_split"]["test"]["n"].get<int>(), 6) << c;
    EXPECT_LE(cfg["execution"]["confirmed"].get<int>(), cfg["execution"]["attempted"].get<int>()) << c;
  }
  EXPECT_TRUE(summary["baselines"].contains("oracle"));
  // the paired gap covers the same 6 decision points, so it is the difference of the two means
  const auto& gap = summary["gaps"]["S3-S1"];
  EXPECT_EQ(gap["all"]["n"].get<int>(), 6);
  EXPECT_NEAR(gap["all"]["gap_pct"].get<double>(),
              summary["configs"]["S3"]["new_objects"]["satisfaction_pct"].get<double>() -
                  summary["configs"]["S1"]["new_objects"]["satisfaction_pct"].get<double>(), 1e-9);
  EXPECT_EQ(gap["test"]["n"].get<int>(), 3);
  const auto run = ReadJsonFile(out / "run.json");
  EXPECT_EQ(run["backends"]["reasoner"], "embedded");
  EXPECT_EQ(run["config"]["protocol"], "paper");
  EXPECT_TRUE(run.contains("git_revision"));
  std::ifstream jsonl(out / "decisions.jsonl");
  std::string line;
  int rows = 0, policy_rows = 0;
  while (std::getline(jsonl, line)) {
    const auto j = nlohmann::json::parse(line);
    EXPECT_TRUE(j["likert"].get<int>() >= 1 && j["likert"].get<int>() <= 5);
    EXPECT_TRUE(j["is_new"].get<bool>());
    // no library name reaches a reasoner: the policy's prompt-side text names class words only
    if (j["policy"] == "policy") {
      ++policy_rows;
      // a retry and a slide say what they did
      if (j["retried"].get<bool>()) {
        EXPECT_NE(j["target_note"].get<std::string>().find("retried: "), std::string::npos) << line;
      }
      if (j["made_room"].get<int>() > 0) {
        EXPECT_NE(j["target_note"].get<std::string>().find("slid "), std::string::npos) << line;
      }
      EXPECT_EQ(j["analysis"].get<std::string>().find(j["object"].get<std::string>()), std::string::npos) << line;
    }
    ++rows;
  }
  EXPECT_EQ(rows, summary["decisions"].get<int>());
  EXPECT_EQ(policy_rows, 18);
}

TEST(Ablation, QuickTidyRunRatesDecisionAndExecutionApart) {
  const auto out = TempDir() / "results";
  std::string output;
  ASSERT_EQ(RunCommand(std::string(HITF_BINARY) + " ablation --protocol tidy --quick --configs S1 --out " + out.string(), output), 0) << output;
  const auto summary = ReadJsonFile(out / "summary.json");
  EXPECT_EQ(summary["protocol"], "tidy");
  EXPECT_EQ(summary["runs"], 3);
  const auto& c = summary["configs"]["S1"];
  EXPECT_GT(c["all_decisions"]["n"].get<int>(), c["new_objects"]["n"].get<int>());  // every object is decided
  EXPECT_EQ(c["execution"]["all_decisions"]["n"], c["all_decisions"]["n"]);
}

TEST(Ablation, BadOptionsAndInputsExit2NamingThem) {
  const auto dir = TempDir();
  const auto out = dir / "results";
  auto run = [&](const std::string& args, const std::string& expect) {
    std::string output;
    EXPECT_EQ(RunCommand(std::string(HITF_BINARY) + " ablation " + args + " --out " + out.string(), output), 2) << args << "\n" << output;
    EXPECT_NE(output.find(expect), std::string::npos) << args << "\n" << output;
  };
  run("--quick --configs S4", "S4");
  run("--protocol table3", "table3");
  run("--trials 0", "--trials");
  run("--episodes " + (DataRoot() / "scenes" / "episodes").string(), "--protocol tidy");
  run("--quick --users /nonexistent", "/nonexistent");
  // the reasoner config's backend is the one used (here: replay without its file)
  std::ofstream(dir / "reasoner.json") << R"({"backend": "replay", "replay_file": "/nonexistent/answers.jsonl"})";
  run("--quick --reasoner-config " + (dir / "reasoner.json").string(), "/nonexistent/answers.jsonl");
  // an episode whose name would leave the results folder is refused
  std::filesystem::create_directories(dir / "episodes");
  std::ofstream(dir / "episodes" / "e.json") << R"({"name": "../../../victim", "objects": ["pen_blue_plastic"],
    "steps": [{"do": "arrive", "user": "grace"}, {"do": "tidy"}]})";
  run("--protocol tidy --episodes " + (dir / "episodes").string(), "e.json: name");
  EXPECT_FALSE(std::filesystem::exists(out / "summary.json"));  // nothing was run
}

TEST(Ablation, AFailedRunLeavesThePreviousResultsAsTheyWere) {
  const auto dir = TempDir();
  const auto out = dir / "results";
  std::filesystem::create_directories(dir / "one");
  std::filesystem::create_directories(dir / "two");
  // the same episode twice; in the second run a later episode's scene does not compile
  auto episode = ReadJsonFile(DataRoot() / "scenes" / "episodes" / "alice_new_objects.json");
  episode["name"] = "a_good";
  std::ofstream(dir / "one" / "a_good.json") << episode.dump();
  std::ofstream(dir / "two" / "a_good.json") << episode.dump();
  std::ofstream(dir / "broken.xml") << "<mujoco>\n<worldbody>\n<geom type=\"nosuch\"/>\n</worldbody>\n</mujoco>\n";
  episode["name"] = "b_broken";
  episode["scene"] = (dir / "broken.xml").string();
  std::ofstream(dir / "two" / "b_broken.json") << episode.dump();
  const std::string ablation = std::string(HITF_BINARY) + " ablation --protocol tidy --configs S1 --out " + out.string();
  std::string output;
  ASSERT_EQ(RunCommand(ablation + " --episodes " + (dir / "one").string(), output), 0) << output;
  auto read = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string run_before = read(out / "run.json"), decisions_before = read(out / "decisions.csv");
  std::vector<std::string> stores_before;
  for (const auto& e : std::filesystem::recursive_directory_iterator(out)) stores_before.push_back(e.path().string());

  output.clear();
  EXPECT_EQ(RunCommand(ablation + " --episodes " + (dir / "two").string(), output), 2) << output;
  EXPECT_NE(output.find("broken.xml: MJCF error"), std::string::npos) << output;
  EXPECT_NE(output.find("was left as it was"), std::string::npos) << output;
  EXPECT_EQ(std::count(output.begin(), output.end(), '\n'), 1) << "one line: " << output;
  EXPECT_EQ(read(out / "run.json"), run_before);
  EXPECT_EQ(read(out / "decisions.csv"), decisions_before);
  std::vector<std::string> stores_after;
  for (const auto& e : std::filesystem::recursive_directory_iterator(out)) stores_after.push_back(e.path().string());
  EXPECT_EQ(stores_after, stores_before) << "the stores of the failed run did not mix in";
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    EXPECT_EQ(e.path().filename().string().find(".results.partial"), std::string::npos) << "left behind: " << e.path();
  }
  // a bad backend name is refused before anything is written
  const auto fresh = dir / "fresh";
  output.clear();
  EXPECT_EQ(RunCommand(std::string(HITF_BINARY) + " ablation --quick --perception nope --out " + fresh.string(), output), 2) << output;
  EXPECT_NE(output.find("unknown perception backend 'nope'"), std::string::npos) << output;
  EXPECT_FALSE(std::filesystem::exists(fresh));
  // an input inside --out would go with the folder it replaces: refused
  output.clear();
  EXPECT_EQ(RunCommand(ablation + " --episodes " + (out / "run.json").string(), output), 2) << output;
  EXPECT_NE(output.find("lies inside the output folder"), std::string::npos) << output;
  EXPECT_EQ(read(out / "run.json"), run_before);
  // a folder that is not a results folder is not replaced
  std::filesystem::create_directories(dir / "mine");
  std::ofstream(dir / "mine" / "notes.txt") << "mine";
  output.clear();
  EXPECT_EQ(RunCommand(std::string(HITF_BINARY) + " ablation --quick --configs S1 --out " + (dir / "mine").string(), output), 2) << output;
  EXPECT_TRUE(std::filesystem::exists(dir / "mine" / "notes.txt"));
}

}  // namespace
}  // namespace hitf::harness
