// Runs a shell command for the CLI tests of tests/harness, capturing stdout and stderr.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace hitf::harness {

/// Runs `cmd` with stderr joined to stdout, appends what it printed to `output`, and returns its
/// exit status (-1 when it did not exit normally).
inline int RunCommand(const std::string& cmd, std::string& output) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return -1;
  std::array<char, 4096> buf;
  while (size_t n = fread(buf.data(), 1, buf.size(), p)) output.append(buf.data(), n);
  const int status = pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace hitf::harness
