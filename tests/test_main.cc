// Test entry point: any MuJoCo warning fails the running test; a MuJoCo error aborts loudly. Each
// test process works in a scratch folder of its own ($TMPDIR for it and for every hitf it starts),
// removed when it ends, so the suite leaves nothing behind in /tmp.
#include <stdlib.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include "tests/test_files.h"

std::filesystem::path hitf::testing_files::SourceRoot() { return HITF_SOURCE_ROOT; }

namespace {

// the scratch folder under the $TMPDIR the process was given (or /tmp); removed at exit
struct ScratchTmpdir {
  std::string path;
  ScratchTmpdir() {
    const char* base = std::getenv("TMPDIR");
    std::string pattern = std::string(base && *base ? base : "/tmp") + "/hitf_tests_XXXXXX";
    if (mkdtemp(pattern.data())) {
      path = pattern;
      // like /tmp itself: tests that drop to another user (a store read by nobody) reach it too
      std::error_code ec;
      std::filesystem::permissions(path, std::filesystem::perms::all | std::filesystem::perms::sticky_bit, ec);
      setenv("TMPDIR", path.c_str(), 1);
    }
  }
  ~ScratchTmpdir() {
    std::error_code ec;
    if (!path.empty()) std::filesystem::remove_all(path, ec);
  }
};

}  // namespace

int main(int argc, char** argv) {
  const ScratchTmpdir scratch;
  testing::InitGoogleTest(&argc, argv);
  mju_user_warning = [](const char* msg) { ADD_FAILURE() << "MuJoCo warning: " << msg; };
  mju_user_error = [](const char* msg) {
    std::fprintf(stderr, "MuJoCo error: %s\n", msg);
    std::abort();
  };
  return RUN_ALL_TESTS();
}
