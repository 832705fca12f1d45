// Scratch files for tests: a fresh folder per test, and small files written into it.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

namespace hitf::testing_files {

/// The checkout the tests were built from (its tests/data, scenes/, assets/). Defined once, in
/// test_main.cc, so that no other test file's compile command holds the checkout's path.
std::filesystem::path SourceRoot();

/// A fresh, empty folder for the running test: /tmp/hitf_<prefix>_<test name>_<pid>.
inline std::filesystem::path TestTempDir(const std::string& prefix) {
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  auto dir = std::filesystem::temp_directory_path() / ("hitf_" + prefix + "_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// `name` in this process's scratch folder /tmp/hitf_<prefix>_<pid> (made if missing, never emptied:
/// the files of earlier tests of the process stay).
inline std::filesystem::path ProcessTempPath(const std::string& prefix, const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("hitf_" + prefix + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir / name;
}

/// Writes `text` to `path` (binary) and returns the path.
inline std::filesystem::path WriteTestFile(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

}  // namespace hitf::testing_files
