// Shared helpers for the sim tests: the shipped manifest and library (loaded once per process),
// temporary folders, and writing inline MJCF/JSON fixtures.
#pragma once

#include <atomic>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>

#include "sim/sim.h"

namespace hitf::sim::testing {

inline const SceneManifest& DefaultManifest() {
  static const SceneManifest m = SceneManifest::Resolve("desk_default");
  return m;
}

inline const ObjectLibrary& Library() {
  static const ObjectLibrary lib = ObjectLibrary::LoadDefault();
  return lib;
}

/// A fresh empty folder under the system temp dir, unique per test.
inline std::filesystem::path TempDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  auto dir = std::filesystem::temp_directory_path() /
             ("hitf_test_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline void WriteFile(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

inline std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// The library's object names in batches of at most `n` (a desk holds about ten at once).
inline std::vector<std::vector<std::string>> LibraryBatches(size_t n) {
  std::vector<std::vector<std::string>> batches;
  for (const auto& o : Library().objects()) {
    if (batches.empty() || batches.back().size() == n) batches.emplace_back();
    batches.back().push_back(o.name);
  }
  return batches;
}

/// Objects by name as placements with sampled poses.
inline std::vector<ObjectPlacement> Placements(const std::vector<std::string>& names) {
  std::vector<ObjectPlacement> out;
  for (const auto& n : names) out.push_back({n, std::nullopt, std::nullopt});
  return out;
}

}  // namespace hitf::sim::testing
