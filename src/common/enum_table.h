// hitf_common: one table per enum for its names, so that naming a value, parsing a name and the
// "valid: ..." list of every error come from one place.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/common.h"

namespace hitf {

/// The names of an enum's values, in the order a reader should see them. Lookups are linear (the
/// tables are short). Immutable after construction; safe to share between threads.
template <typename E, size_t N>
class EnumTable {
 public:
  using Entry = std::pair<E, std::string_view>;
  constexpr explicit EnumTable(const std::array<Entry, N>& entries) : entries_(entries) {}

  /// The name of `value`; std::logic_error for a value the table lacks (a programming error).
  std::string_view Name(E value) const {
    for (const auto& [v, name] : entries_) {
      if (v == value) return name;
    }
    throw std::logic_error("EnumTable: a value without a name (" + std::to_string(int(value)) + ")");
  }
  /// The value named `name`, if any.
  std::optional<E> Find(std::string_view name) const {
    for (const auto& [v, n] : entries_) {
      if (n == name) return v;
    }
    return std::nullopt;
  }
  /// The value named `name`; InputError(file, field, "unknown WHAT 'name' (valid: ...)") otherwise.
  E Parse(std::string_view name, const std::string& file, const std::string& field, std::string_view what) const {
    if (auto v = Find(name)) return *v;
    throw InputError(file, field, "unknown " + std::string(what) + " '" + std::string(name) + "' (valid: " + ValidNames() + ")");
  }
  /// Every name, in table order.
  std::vector<std::string> Names() const {
    std::vector<std::string> out;
    for (const auto& entry : entries_) out.emplace_back(entry.second);
    return out;
  }
  /// "a, b, c": the names for an error's list of valid choices.
  std::string ValidNames() const { return JoinNames(Names()); }
  /// Every value, in table order.
  std::vector<E> Values() const {
    std::vector<E> out;
    for (const auto& entry : entries_) out.push_back(entry.first);
    return out;
  }

 private:
  std::array<Entry, N> entries_;
};

/// Builds an EnumTable from a braced list: `MakeEnumTable<Color>({{{Color::kRed, "red"}, ...}})`.
template <typename E, size_t N>
constexpr EnumTable<E, N> MakeEnumTable(const std::pair<E, std::string_view> (&entries)[N]) {
  std::array<std::pair<E, std::string_view>, N> a{};
  for (size_t i = 0; i < N; ++i) a[i] = entries[i];
  return EnumTable<E, N>(a);
}

}  // namespace hitf
