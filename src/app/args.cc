#include "app/internal/args.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>

#include "common/output_folder.h"

namespace hitf::app {

Args::Args(const std::vector<OptionSpec>& specs, int argc, char** argv, int first, size_t max_positional) : specs_(specs) {
  for (int i = first; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      help_ = true;
      continue;
    }
    if (a.rfind("--", 0) != 0) {
      positional_.push_back(a);
      continue;
    }
    std::string name = a.substr(2), value;
    bool has_value = false;
    if (auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_value = true;
    }
    const OptionSpec* spec = Find(name);
    if (!spec) throw UsageError("unknown option --" + name + " (see --help)");
    if (values_.count(name)) throw UsageError("option --" + name + " is given more than once");
    if (spec->value_name.empty()) {
      if (has_value) throw UsageError("option --" + name + " takes no value");
      values_[name] = "1";
      continue;
    }
    if (!has_value) {
      if (i + 1 >= argc) throw UsageError("option --" + name + " needs a value " + spec->value_name);
      value = argv[++i];
    }
    if (value.empty()) throw UsageError("option --" + name + " needs a non-empty value " + spec->value_name);
    values_[name] = value;
  }
  if (!help_ && positional_.size() > max_positional) throw UsageError("unexpected argument '" + positional_[max_positional] + "'");
  if (!help_ && Find("out")) RefuseInputsInsideOut();
}

void Args::RefuseInputsInsideOut() const {
  const std::optional<std::string> out = Get("out");
  if (!out) return;
  // every value that names something on disk is taken for an input (list items one by one), and
  // so are the data folders the environment names
  std::vector<NamedInput> inputs;
  for (const auto& [name, value] : values_) {
    if (name == "out") continue;
    inputs.push_back({"--" + name, value});
    if (value.find(',') == std::string::npos) continue;
    std::istringstream items(value);
    for (std::string item; std::getline(items, item, ',');) inputs.push_back({"--" + name, item});
  }
  for (const auto& p : positional_) inputs.push_back({"argument '" + p + "'", p});
  for (const char* variable : {"HITF_DATA_DIR", "WNSEARCHDIR"}) {
    if (const char* value = std::getenv(variable); value && *value) inputs.push_back({variable, value});
  }
  RefuseInputsInside(inputs, *out);
}

const OptionSpec* Args::Find(const std::string& name) const {
  for (const auto& s : specs_) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

bool Args::Flag(const std::string& name) const { return values_.count(name) > 0; }

std::optional<std::string> Args::Get(const std::string& name) const {
  if (auto it = values_.find(name); it != values_.end()) return it->second;
  if (const OptionSpec* s = Find(name); s && !s->default_value.empty()) return s->default_value;
  return std::nullopt;
}

std::string Args::Require(const std::string& name) const {
  auto v = Get(name);
  if (!v) throw UsageError("missing required option --" + name);
  return *v;
}

long long Args::Integer(const std::string& name, long long lo, long long hi) const {
  const std::string v = Require(name);
  long long out = 0;
  const char* end = v.data() + v.size();
  const auto [ptr, ec] = std::from_chars(v.data(), end, out);  // no spaces, no '+', no overflow
  const std::string range = std::to_string(lo) + ".." + std::to_string(hi);
  if (v.empty() || ec != std::errc() || ptr != end) {
    throw UsageError("option --" + name + " expects an integer in " + range + ", got '" + v + "'");
  }
  if (out < lo || out > hi) throw UsageError("option --" + name + " must lie in " + range + ", got " + v);
  return out;
}

namespace {

// a whole string as a finite decimal number (no spaces, no '+'); false otherwise
bool ParseFinite(const std::string& v, double* out) {
  const char* end = v.data() + v.size();
  const auto [ptr, ec] = std::from_chars(v.data(), end, *out);
  return !v.empty() && ec == std::errc() && ptr == end && std::isfinite(*out);
}

}  // namespace

double Args::Number(const std::string& name, double lo, double hi) const {
  const std::string v = Require(name);
  double out = 0;
  std::ostringstream range;
  range << "[" << lo << ", " << hi << "]";
  if (!ParseFinite(v, &out)) {
    throw UsageError("option --" + name + " expects a number in " + range.str() + ", got '" + v + "'");
  }
  if (out < lo || out > hi) throw UsageError("option --" + name + " must lie in " + range.str() + ", got " + v);
  return out;
}

std::vector<double> Args::Numbers(const std::string& name, size_t min_count, size_t max_count, const std::string& shape) const {
  const std::string v = Require(name);
  std::vector<double> out;
  size_t start = 0;
  while (true) {
    const size_t comma = v.find(',', start);
    const std::string item = v.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    double x = 0;
    if (!ParseFinite(item, &x)) throw UsageError("--" + name + ": '" + item + "' is not a number (expected " + shape + ")");
    out.push_back(x);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (out.size() < min_count || out.size() > max_count) {
    throw UsageError("--" + name + ": expected " + std::to_string(min_count) + " to " + std::to_string(max_count) +
                     " comma-separated numbers (" + shape + "), got " + std::to_string(out.size()));
  }
  return out;
}

std::vector<std::string> Args::List(const std::string& name) const {
  const std::string v = Require(name);
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t comma = v.find(',', start);
    out.push_back(v.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (out.back().empty()) throw UsageError("option --" + name + " has an empty item in '" + v + "' (expected A,B,...)");
    if (std::find(out.begin(), out.end() - 1, out.back()) != out.end() - 1) {
      throw UsageError("option --" + name + " names '" + out.back() + "' twice");
    }
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

OptionSpec MaxInputOption() {
  return {"max-input-mb", "N", "cap in MiB on one JSON input file and on one JSONL line (default 64 and 16; nesting is capped at 64 levels)", ""};
}

JsonLimits JsonLimitsFromArgs(const Args& args) {
  JsonLimits limits;
  if (args.Accepts("max-input-mb")) limits.raise_hint = "--max-input-mb sets it";  // named only where it is taken
  if (!args.Get("max-input-mb")) return limits;
  limits.max_file_bytes = limits.max_line_bytes = size_t(args.Integer("max-input-mb", 1, 65536)) << 20;
  return limits;
}

void RethrowKeepingOutput(const std::string& out) {
  const std::string kept = " (" + out + " was left as it was)";
  try {
    throw;
  } catch (const UsageError&) {
    throw;
  } catch (const BusyError& e) {
    throw BusyError(e.what() + kept);
  } catch (const InputError& e) {
    throw InputError(e.file(), e.field(), e.reason() + kept);
  } catch (const std::exception& e) {
    throw std::runtime_error(e.what() + kept);
  }
}

std::string HelpText(const std::string& usage, const std::string& summary, const std::vector<OptionSpec>& specs) {
  std::ostringstream out;
  out << "usage: " << usage << "\n\n" << summary << "\n\noptions:\n";
  for (const auto& s : specs) {
    std::string left = "  --" + s.name + (s.value_name.empty() ? "" : " " + s.value_name);
    out << left << std::string(left.size() < 30 ? 30 - left.size() : 1, ' ') << s.help;
    if (!s.default_value.empty()) out << " (default: " << s.default_value << ")";
    out << "\n";
  }
  out << "  --help                      this text\n";
  return out.str();
}

int RunCommand(const std::vector<OptionSpec>& specs, int argc, char** argv, int first, size_t max_positional, const CommandHelp& help,
               const std::function<int(const Args& args)>& body) {
  const Args args(specs, argc, argv, first, max_positional);
  if (args.help()) {
    std::cout << HelpText(help.usage, help.summary, specs);
    return 0;
  }
  return body(args);
}

}  // namespace hitf::app
