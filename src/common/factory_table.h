// hitf_common: the lookups every factory table shares (a plain array of backends, default first,
// each with a `name` and what the harness needs to know of it), so no table repeats them.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "common/common.h"

namespace hitf {

/// The names of a factory table's backends, in table order (the default first).
template <typename Backend, size_t N>
std::vector<std::string> BackendNamesOf(const Backend (&table)[N]) {
  std::vector<std::string> names;
  for (const auto& b : table) names.emplace_back(b.name);
  return names;
}

/// The backend named `name`; InputError(option, "", "unknown WHAT backend 'name' (valid: ...)") otherwise.
template <typename Backend, size_t N>
const Backend& FindBackend(const Backend (&table)[N], std::string_view name, const std::string& option, std::string_view what) {
  for (const auto& b : table) {
    if (name == b.name) return b;
  }
  throw InputError(option, "", "unknown " + std::string(what) + " backend '" + std::string(name) + "' (valid: " + JoinNames(BackendNamesOf(table)) +
                                   ")");
}

}  // namespace hitf
