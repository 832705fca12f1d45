// End-to-end tests of the `hitf` binary: exit codes, one-line errors, files written.
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "common/common.h"

namespace hitf {
namespace {

struct Result {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

Result RunHitf(const std::string& args) {
  Result r;
  const std::string cmd = std::string(HITF_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  while (size_t n = fread(buf.data(), 1, buf.size(), p)) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::filesystem::path TempDir() {
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  auto dir = std::filesystem::temp_directory_path() / ("hitf_cli_" + std::string(info->name()) + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(Cli, HelpWorksForTheToolAndEverySubcommand) {
  const Result top = RunHitf("--help");
  EXPECT_EQ(top.exit_code, 0);
  for (const char* sub : {"render", "objects", "scenes"}) {
    EXPECT_NE(top.output.find(sub), std::string::npos) << sub;
    const Result r = RunHitf(std::string(sub) + " --help");
    EXPECT_EQ(r.exit_code, 0) << sub;
    EXPECT_NE(r.output.find("usage: hitf " + std::string(sub)), std::string::npos) << r.output;
  }
  EXPECT_EQ(RunHitf("frobnicate").exit_code, 2);
}

TEST(Cli, RenderWritesEveryFile) {
  const auto out = TempDir() / "render";
  const Result r = RunHitf("render --scene desk_default --camera desk_rgbd --lighting dim --seed 3 --out " + out.string());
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
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args);
    const Result r = RunHitf(c.args);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(c.expected), std::string::npos) << r.output;
    EXPECT_LE(std::count(r.output.begin(), r.output.end(), '\n'), 3) << "errors are short: " << r.output;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out")) << "nothing is written on bad input";
}

TEST(Cli, ObjectsAndScenesList) {
  const Result objects = RunHitf("objects --json");
  ASSERT_EQ(objects.exit_code, 0) << objects.output;
  const auto list = nlohmann::json::parse(objects.output);
  EXPECT_GE(list.size(), 40u);
  for (const auto& o : list) {
    for (const char* key : {"name", "category", "color", "shape", "material", "function", "size_m", "mass_kg"}) {
      EXPECT_TRUE(o.contains(key)) << key;
    }
  }
  const Result table = RunHitf("objects");
  EXPECT_EQ(table.exit_code, 0);
  EXPECT_NE(table.output.find("perfume_pink_glass"), std::string::npos);
  const Result scenes = RunHitf("scenes --json");
  ASSERT_EQ(scenes.exit_code, 0) << scenes.output;
  EXPECT_EQ(nlohmann::json::parse(scenes.output)[0]["name"], "desk_default");
  EXPECT_EQ(nlohmann::json::parse(scenes.output)[0]["letter_to_coord"].size(), 9u);
}

}  // namespace
}  // namespace hitf
