// hitf_app: the `hitf` command line. Each subcommand parses its options, runs, prints to
// stdout/stderr and returns the process exit code: 0 success, 1 runtime failure (e.g. no GL
// context), 2 bad input or usage (one-line message naming the problem).
#pragma once

namespace hitf::app {

/// Runs `hitf ARGS...`; returns the exit code.
int RunCli(int argc, char** argv);

}  // namespace hitf::app
