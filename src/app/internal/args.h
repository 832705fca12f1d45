// A small command-line option parser for the hitf subcommands: --name VALUE, --name=VALUE and
// boolean --flag; unknown options and missing values are usage errors (exit 2).
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/common.h"

namespace hitf::app {

/// A usage error: printed as one line, exit code 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One option a subcommand accepts.
struct OptionSpec {
  std::string name;          // without the leading "--"
  std::string value_name;    // empty for a boolean flag
  std::string help;
  std::string default_value; // shown in --help; empty: no default
};

/// Parsed options of one subcommand.
class Args {
 public:
  /// Parses argv[first..] against `specs`; throws UsageError for an unknown option, one given twice,
  /// a missing or empty value, and more than `max_positional` arguments that are not options
  /// (unless "--help"/"-h", which sets help(), is among them).
  Args(const std::vector<OptionSpec>& specs, int argc, char** argv, int first, size_t max_positional = 0);
  bool help() const { return help_; }
  bool Flag(const std::string& name) const;
  /// Whether the subcommand takes the option at all.
  bool Accepts(const std::string& name) const { return Find(name) != nullptr; }
  /// Whether the option was given on the command line (its default does not count).
  bool Given(const std::string& name) const { return values_.count(name) > 0; }
  std::optional<std::string> Get(const std::string& name) const;
  /// The value, or the spec's default; throws UsageError when neither exists.
  std::string Require(const std::string& name) const;
  /// Integer value (or default) in [lo, hi]: plain decimal digits with an optional '-', nothing
  /// around them; throws UsageError naming the option when malformed or out of range.
  long long Integer(const std::string& name, long long lo, long long hi) const;
  /// Decimal number value (or default) in [lo, hi], nothing around it; throws UsageError naming
  /// the option when malformed, not finite or out of range.
  double Number(const std::string& name, double lo, double hi) const;
  /// A comma-separated list value ("a,b,c"); throws UsageError naming the option for an empty
  /// list, an empty item ("a,,b", ",,,") or an item named twice.
  std::vector<std::string> List(const std::string& name) const;
  /// A comma-separated list of `min_count` to `max_count` decimal numbers ("0.2,0.1,30"; items may
  /// repeat); throws UsageError naming the option and `shape` (e.g. "X,Y[,YAW_DEG]") otherwise.
  std::vector<double> Numbers(const std::string& name, size_t min_count, size_t max_count, const std::string& shape) const;
  const std::vector<std::string>& positional() const { return positional_; }

 private:
  // the rule that a command never replaces a folder holding one of its inputs, for every command
  // with --out: InputError naming the first option (or argument) whose path lies inside --out
  void RefuseInputsInsideOut() const;
  const OptionSpec* Find(const std::string& name) const;
  std::vector<OptionSpec> specs_;
  std::map<std::string, std::string> values_;
  std::vector<std::string> positional_;
  bool help_ = false;
};

/// --max-input-mb: the subcommands that read user JSON take it to raise the input caps.
OptionSpec MaxInputOption();
/// The caps --max-input-mb gives (the defaults when absent); UsageError when out of range.
JsonLimits JsonLimitsFromArgs(const Args& args);

/// For a command that writes `out` through a StagedFolder; call it inside a catch block. Rethrows
/// the exception being handled with " (OUT was left as it was)" added, keeping its kind
/// (InputError stays exit 2); usage errors, which come before anything is written, pass unchanged.
[[noreturn]] void RethrowKeepingOutput(const std::string& out);

/// Formats a subcommand's --help text.
std::string HelpText(const std::string& usage, const std::string& summary, const std::vector<OptionSpec>& specs);

/// What a subcommand's --help says besides its options: the usage line and a summary.
struct CommandHelp {
  std::string usage, summary;
};

/// The skeleton every subcommand shares: parses argv[first..] against `specs` (at most
/// `max_positional` arguments that are not options), prints the --help text when asked (exit 0),
/// and otherwise returns what `body` returns for the parsed options. Errors pass to the caller
/// (the CLI prints them on one line: usage and input errors exit 2, others 1).
int RunCommand(const std::vector<OptionSpec>& specs, int argc, char** argv, int first, size_t max_positional, const CommandHelp& help,
               const std::function<int(const Args& args)>& body);

}  // namespace hitf::app
