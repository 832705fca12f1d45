#include "common/params.h"

#include <set>
#include <sstream>

namespace hitf {

std::string NumberText(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

std::string Replace(std::string text, char from, char to) {
  std::replace(text.begin(), text.end(), from, to);
  return text;
}

void RejectUnknownParamKeys(const nlohmann::json& json, const std::vector<std::string>& keys, const std::string& file,
                            const std::string& prefix) {
  if (!json.is_object()) throw InputError(file, prefix.empty() ? "" : prefix.substr(0, prefix.size() - 1), "must be a JSON object");
  // the names at this level: the next component of every key under the prefix, and which of them
  // are parameters (leaves) rather than groups
  std::set<std::string> names, leaves;
  for (const auto& key : keys) {
    if (key.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = key.substr(prefix.size());
    const size_t dot = rest.find('.');
    names.insert(rest.substr(0, dot));
    if (dot == std::string::npos) leaves.insert(rest);
  }
  for (const auto& [name, value] : json.items()) {
    if (!names.count(name)) {
      throw InputError(file, prefix + name, "unknown key (valid: " + JoinNames({names.begin(), names.end()}) + ")");
    }
    if (!leaves.count(name)) RejectUnknownParamKeys(value, keys, file, prefix + name + ".");
  }
}

}  // namespace hitf
