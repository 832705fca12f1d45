// Command-line options made from a table of parameters (common/params.h): the OptionSpecs that
// --help lists and the parsing of the options given, so that a subcommand declares none by hand.
#pragma once

#include <string>
#include <vector>

#include "app/internal/args.h"
#include "common/params.h"
#include "harness/experiment_spec.h"

namespace hitf::app {

/// A default as --help shows it ("" for none: an empty text, a null, a false flag).
inline std::string DefaultText(const nlohmann::json& value) {
  if (value.is_string()) return value.get<std::string>();
  if (value.is_boolean() || value.is_null() || value.is_object()) return "";
  if (value.is_array()) {
    std::string out;
    for (const auto& item : value) out += (out.empty() ? "" : ",") + (item.is_string() ? item.get<std::string>() : item.dump());
    return out;
  }
  return value.dump();
}

/// The experiment spec's checks across options, for options from the command line: their errors
/// name the options, so they come as usage errors ("--yolo is for --perception onnx").
inline void CheckOptions(const harness::AblationOptions& options) {
  try {
    harness::CheckExperimentSpec(options, "");
  } catch (const InputError& e) {
    throw UsageError(e.reason());
  }
}

/// The options of `params` that have a flag, with `defaults`' values shown as their defaults.
template <typename T>
std::vector<OptionSpec> OptionSpecsOf(const std::vector<Param<T>>& params, const T& defaults) {
  std::vector<OptionSpec> specs;
  for (const auto& p : params) {
    if (p.flag.empty()) continue;
    if (p.type != ParamType::kFlag) {
      specs.push_back({p.flag, p.value_name, p.help, DefaultText(p.get(defaults))});
      continue;
    }
    // a flag in both senses: the one that changes the default first, and the other (which undoes a --spec's)
    const bool on = p.get(defaults).template get<bool>();
    specs.push_back({p.Option(defaults), "", on ? p.help + " (on by default; this option turns it off)" : p.help, ""});
    specs.push_back({on ? p.flag : "no-" + p.flag, "", on ? "the default: " + p.help : "the default: not " + p.flag, ""});
  }
  return specs;
}

/// Sets in `config` every parameter whose option was given (the others keep config's values);
/// UsageError or InputError naming the option for a malformed value, one out of range or not
/// among the choices.
template <typename T>
void ApplyArgs(const std::vector<Param<T>>& params, const Args& args, T& config) {
  for (const auto& p : params) {
    if (p.flag.empty()) continue;
    const bool flag = p.type == ParamType::kFlag;
    const std::string option = flag && args.Given("no-" + p.flag) ? "no-" + p.flag : p.flag;
    if (!args.Given(option)) continue;
    if (flag && args.Given(p.flag) && args.Given("no-" + p.flag)) throw UsageError("--" + p.flag + " and --no-" + p.flag + " contradict each other");
    nlohmann::json value;
    switch (p.type) {
      case ParamType::kFlag: value = option == p.flag; break;
      case ParamType::kInteger: value = args.Integer(option, (long long)p.min, (long long)p.max); break;
      case ParamType::kNumber: value = args.Number(option, p.min, p.max); break;
      case ParamType::kList: value = args.List(option); break;
      case ParamType::kText: value = args.Require(option); break;
      case ParamType::kJson: throw UsageError("--" + option + " takes JSON: give it in a --spec file");
    }
    SetParam(p, config, value, "--" + option, "");
  }
}

}  // namespace hitf::app
