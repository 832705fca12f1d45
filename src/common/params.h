// hitf_common: parameters declared once (name, type, range, default, help), as OMPL declares a
// planner's parameters. From one table of Param<T> come a config's JSON (ToJson), its strict reader
// (FromJson: unknown keys, wrong types and out-of-range values are InputErrors naming the file and
// the key), the command line's options and the Python keyword arguments.
#pragma once

#include <algorithm>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/common.h"

namespace hitf {

/// What a parameter holds.
enum class ParamType {
  kFlag,     // true or false; on the command line --flag (or --no-flag when the default is true)
  kInteger,  // a whole number in [min, max]
  kNumber,   // a finite number in [min, max]
  kText,     // a string; one of `choices` when they are given
  kList,     // a list of strings, each one of `choices` when they are given (on the command line "a,b,c")
  kJson,     // a JSON object read and checked by `set` (a nested config with its own FromJson)
};

/// Throws InputError when `json` is not an object or holds a key (at any level below `prefix`)
/// that no dotted key in `keys` names; the error lists the valid keys at that level.
void RejectUnknownParamKeys(const nlohmann::json& json, const std::vector<std::string>& keys, const std::string& file,
                            const std::string& prefix);

/// A number as a person writes it ("1", "0.5", "1e+06").
std::string NumberText(double value);

/// `text` with every `from` replaced by `to`.
std::string Replace(std::string text, char from, char to);

/// One parameter of a config struct T.
template <typename T>
struct Param {
  std::string key;    // where it lives in the config's JSON, dotted for nesting ("paper.trials_per_user")
  std::string flag;   // the command-line option without "--" and the Python keyword ('-' as '_'); "" for JSON only
  ParamType type = ParamType::kText;
  std::string value_name;  // for --help ("N", "DIR"); unused for flags
  std::string help;        // one line
  double min = 0, max = 0;           // kInteger, kNumber
  std::vector<std::string> choices;  // kText, kList: the valid values (empty: any)
  bool nullable = false;             // null is a value: "unset", the backend's own default
  std::function<nlohmann::json(const T&)> get;
  /// Sets the value; it has been checked against the type, range and choices. May throw InputError
  /// for checks of its own: its file is replaced by the caller's, its field (if any) is taken as a
  /// key inside this parameter.
  std::function<void(T&, const nlohmann::json&)> set;

  /// The command-line option: "--flag", "--no-flag" for a flag whose default is true.
  std::string Option(const T& defaults) const {
    return type == ParamType::kFlag && get(defaults).template get<bool>() ? "no-" + flag : flag;
  }
};

/// Checks `value` against the parameter's type, range and choices; InputError(file, field, reason).
template <typename T>
void CheckParamValue(const Param<T>& p, const nlohmann::json& value, const std::string& file, const std::string& field) {
  auto fail = [&](const std::string& reason) { throw InputError(file, field, reason); };
  if (p.nullable && value.is_null()) return;
  const std::string range = "must lie in [" + NumberText(p.min) + ", " + NumberText(p.max) + "]";
  auto check_choice = [&](const std::string& v) {
    if (!p.choices.empty() && std::find(p.choices.begin(), p.choices.end(), v) == p.choices.end()) {
      fail("'" + v + "' is not one of " + JoinNames(p.choices));
    }
  };
  switch (p.type) {
    case ParamType::kFlag:
      if (!value.is_boolean()) fail("must be true or false");
      return;
    case ParamType::kInteger:
      if (!value.is_number_integer()) fail("must be a whole number");
      if (double(value.get<int64_t>()) < p.min || double(value.get<int64_t>()) > p.max) {
        fail(range);
      }
      return;
    case ParamType::kNumber:
      if (!value.is_number()) fail("must be a number");
      if (!(value.get<double>() >= p.min && value.get<double>() <= p.max)) fail(range);
      return;
    case ParamType::kText:
      if (!value.is_string()) fail("must be a string");
      check_choice(value.get<std::string>());
      return;
    case ParamType::kList:
      if (!value.is_array()) fail("must be a list of strings");
      for (size_t i = 0; i < value.size(); ++i) {
        if (!value[i].is_string()) fail("must be a list of strings");
        check_choice(value[i].get<std::string>());
        for (size_t j = 0; j < i; ++j) {
          if (value[j] == value[i]) fail("names '" + value[i].get<std::string>() + "' twice");
        }
      }
      return;
    case ParamType::kJson:
      if (!value.is_object()) fail("must be a JSON object");
      return;
  }
}

/// Sets parameter `p` of `config` from `value` after checking it; errors name `file` and `field`.
template <typename T>
void SetParam(const Param<T>& p, T& config, const nlohmann::json& value, const std::string& file, const std::string& field) {
  CheckParamValue(p, value, file, field);
  try {
    p.set(config, value);
  } catch (const InputError& e) {
    // a nested config's reader names the key inside it
    throw InputError(file, e.field().empty() ? field : field.empty() ? e.field() : field + "." + e.field(), e.reason());
  }
}

/// The config as JSON: every parameter at its (dotted) key.
template <typename T>
nlohmann::json ParamsToJson(const std::vector<Param<T>>& params, const T& config) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& p : params) j[nlohmann::json::json_pointer("/" + Replace(p.key, '.', '/'))] = p.get(config);
  return j;
}

/// The dotted keys of `params`.
template <typename T>
std::vector<std::string> KeysOfParams(const std::vector<Param<T>>& params) {
  std::vector<std::string> keys;
  for (const auto& p : params) keys.push_back(p.key);
  return keys;
}

/// Reads a config from JSON over `base` (absent keys keep base's values). InputError naming `file`
/// and the dotted key for an unknown key (with the valid ones at that level), a wrong type or a
/// value out of range.
template <typename T>
T ParamsFromJson(const std::vector<Param<T>>& params, const nlohmann::json& json, const std::string& file, T base = {}) {
  RejectUnknownParamKeys(json, KeysOfParams(params), file, "");
  for (const auto& p : params) {
    const auto pointer = nlohmann::json::json_pointer("/" + Replace(p.key, '.', '/'));
    if (json.contains(pointer)) SetParam(p, base, json.at(pointer), file, p.key);
  }
  return base;
}

}  // namespace hitf
