// What the ablation's runner and its merger share: run.json's facts about the machine and the time.
#pragma once

#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>

namespace hitf::harness::internal {

/// The current UTC time as ISO 8601 ("2026-12-22T03:08:55Z").
inline std::string NowIso() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

/// The CPU's model name from /proc/cpuinfo ("unknown" elsewhere).
inline std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  }
  return "unknown";
}

}  // namespace hitf::harness::internal
