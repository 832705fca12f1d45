// A users folder for quick ablation runs in the harness tests: one dev and one test user, copies
// of shipped ones.
#pragma once

#include <filesystem>

#include "common/common.h"

namespace hitf::harness {

/// Makes `dir`/dev/bob.json and `dir`/test/lena.json and returns `dir`.
inline std::filesystem::path TwoUsers(const std::filesystem::path& dir) {
  for (const char* split : {"dev", "test"}) std::filesystem::create_directories(dir / split);
  std::filesystem::copy_file(DataRoot() / "scenes" / "users" / "dev" / "bob.json", dir / "dev" / "bob.json");
  std::filesystem::copy_file(DataRoot() / "scenes" / "users" / "test" / "lena.json", dir / "test" / "lena.json");
  return dir;
}

}  // namespace hitf::harness
