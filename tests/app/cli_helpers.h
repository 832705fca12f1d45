// Helpers for the end-to-end tests of the `hitf` binary (tests/app).
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace hitf {

/// What a run of `hitf` printed and how it exited.
struct RunResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

/// Runs `hitf ARGS` (a shell command line) with stderr joined to stdout.
inline RunResult RunHitf(const std::string& args) {
  RunResult r;
  const std::string cmd = std::string(HITF_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  while (size_t n = fread(buf.data(), 1, buf.size(), p)) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// A fresh folder for the running test.
inline std::filesystem::path TempDir() {
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  auto dir = std::filesystem::temp_directory_path() / ("hitf_cli_" + std::string(info->name()) + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// The lines of `text` that are JSON objects, parsed (one answer per line).
inline std::vector<nlohmann::json> JsonLines(const std::string& text) {
  std::vector<nlohmann::json> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '{') out.push_back(nlohmann::json::parse(line));
  }
  return out;
}

/// A placement query the embedded reasoner answers with "coffee table".
inline constexpr char kPlaceQuery[] =
    R"({"id": "q1", "history": [{"object": "banana", "tags": {"color": "yellow"}, "location": "coffee table"},)"
    R"( {"object": "apple", "location": "coffee table"}, {"object": "pen", "location": "storage box"},)"
    R"( {"object": "pencil", "location": "storage box"}], "candidates": ["coffee table", "storage box"],)"
    R"( "query": {"name": "orange", "tags": {"color": "orange"}}})";


}  // namespace hitf
