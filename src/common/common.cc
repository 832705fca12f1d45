#include "common/common.h"

#include <algorithm>
#include <fstream>
#include <sstream>

namespace hitf {
namespace internal {
extern const char kGitRevision[];  // generated at build time (internal/git_revision.cmake)
}  // namespace internal

InputError::InputError(std::string file, std::string field, std::string reason)
    : std::runtime_error(file + ": " + (field.empty() ? "" : field + ": ") + reason),
      file_(std::move(file)),
      field_(std::move(field)),
      reason_(std::move(reason)) {}

nlohmann::json ParseJsonText(std::string_view text, int max_depth) {
  // the depth is checked as the parser goes (before a deep value exists to be copied or freed)
  const nlohmann::json::parser_callback_t limit = [max_depth](int depth, nlohmann::json::parse_event_t event, nlohmann::json&) {
    if ((event == nlohmann::json::parse_event_t::object_start || event == nlohmann::json::parse_event_t::array_start) &&
        depth >= max_depth) {
      throw JsonParseFailure("nested deeper than " + std::to_string(max_depth) + " levels", 0);
    }
    return true;
  };
  try {
    return nlohmann::json::parse(text.begin(), text.end(), limit);
  } catch (const nlohmann::json::parse_error& e) {
    throw JsonParseFailure(e.what(), e.byte);
  } catch (const nlohmann::json::out_of_range& e) {
    throw JsonParseFailure("a number is out of range (" + std::string(e.what()) + ")", 0);
  } catch (const nlohmann::json::exception& e) {
    throw JsonParseFailure(e.what(), 0);
  }
}

int LineOfByte(std::string_view text, size_t byte) {
  const size_t offset = std::min<size_t>(byte, text.size());
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + long(offset), '\n'));
}

nlohmann::json ReadJsonFile(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path.string(), "", "cannot read: it is a folder");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "", "cannot open file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  try {
    return ParseJsonText(text);
  } catch (const JsonParseFailure& e) {
    // the line a person can jump to (where the parser knows it)
    const std::string reason = e.byte() ? "malformed JSON at line " + std::to_string(LineOfByte(text, e.byte()))
                                        : "malformed JSON: " + std::string(e.what());
    throw InputError(path.string(), "", reason);
  }
}

void ForEachJsonLine(const std::filesystem::path& path, std::string_view what,
                     const std::function<void(const nlohmann::json& value, const std::string& where)>& on_line) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw InputError(path.string(), "", "cannot read " + std::string(what) + ": it is a folder");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "", "cannot open " + std::string(what));
  std::string line;
  int number = 1;
  for (; std::getline(in, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = path.string() + ":" + std::to_string(number);
    nlohmann::json value;
    try {
      value = ParseJsonText(line);
    } catch (const JsonParseFailure& e) {
      throw InputError(where, "", std::string("malformed JSON: ") + e.what());
    }
    on_line(value, where);
  }
  if (in.bad()) throw InputError(path.string() + ":" + std::to_string(number), "", "read error in " + std::string(what));
}

JsonReader::JsonReader(const nlohmann::json& value, std::string file, std::string where)
    : value_(value), file_(std::move(file)), where_(std::move(where)) {}

std::string JsonReader::PathOf(std::string_view key) const {
  if (where_.empty()) return std::string(key);
  if (!key.empty() && key.front() == '[') return where_ + std::string(key);
  return where_ + "." + std::string(key);
}

void JsonReader::Fail(std::string_view key, std::string_view reason) const {
  throw InputError(file_, PathOf(key), std::string(reason));
}

bool JsonReader::Has(std::string_view key) const {
  return value_.is_object() && value_.contains(key);
}

void JsonReader::RejectUnknownKeys(std::initializer_list<std::string_view> allowed) const {
  if (!value_.is_object()) throw InputError(file_, where_, "expected an object");
  for (const auto& [key, unused] : value_.items()) {
    bool known = false;
    for (auto a : allowed) known = known || a == key;
    if (!known) {
      Fail(key, "unknown key (valid: " + JoinNames(std::vector<std::string>(allowed.begin(), allowed.end())) + ")");
    }
  }
}

const nlohmann::json& JsonReader::Get(std::string_view key) const {
  if (!value_.is_object()) throw InputError(file_, where_, "expected an object");
  auto it = value_.find(key);
  if (it == value_.end()) Fail(key, "missing required field");
  return *it;
}

JsonReader JsonReader::Child(std::string_view key) const {
  return JsonReader(Get(key), file_, PathOf(key));
}

JsonReader JsonReader::Element(size_t index) const {
  if (!value_.is_array()) throw InputError(file_, where_, "expected an array");
  if (index >= value_.size()) throw InputError(file_, where_, "index out of range");
  return JsonReader(value_[index], file_, where_ + "[" + std::to_string(index) + "]");
}

std::string JsonReader::String(std::string_view key) const {
  const auto& v = Get(key);
  if (!v.is_string()) Fail(key, "expected a string");
  return v.get<std::string>();
}

double JsonReader::Number(std::string_view key) const {
  const auto& v = Get(key);
  if (!v.is_number()) Fail(key, "expected a number");
  return v.get<double>();
}

int64_t JsonReader::Integer(std::string_view key) const {
  const auto& v = Get(key);
  if (!v.is_number_integer()) Fail(key, "expected an integer");
  return v.get<int64_t>();
}

bool JsonReader::Bool(std::string_view key) const {
  const auto& v = Get(key);
  if (!v.is_boolean()) Fail(key, "expected true or false");
  return v.get<bool>();
}

std::string JsonReader::String(std::string_view key, std::string_view fallback) const {
  return Has(key) ? String(key) : std::string(fallback);
}
double JsonReader::Number(std::string_view key, double fallback) const {
  return Has(key) ? Number(key) : fallback;
}
int64_t JsonReader::Integer(std::string_view key, int64_t fallback) const {
  return Has(key) ? Integer(key) : fallback;
}
bool JsonReader::Bool(std::string_view key, bool fallback) const {
  return Has(key) ? Bool(key) : fallback;
}

std::vector<double> JsonReader::Numbers(std::string_view key, size_t n) const {
  const auto& v = Get(key);
  if (!v.is_array() || (n != 0 && v.size() != n)) {
    Fail(key, n ? "expected an array of " + std::to_string(n) + " numbers" : "expected an array of numbers");
  }
  std::vector<double> out;
  for (const auto& e : v) {
    if (!e.is_number()) Fail(key, "expected numbers only");
    out.push_back(e.get<double>());
  }
  return out;
}

size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t prev = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t cur = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, prev + (a[i - 1] == b[j - 1] ? 0 : 1)});
      prev = cur;
    }
  }
  return row[b.size()];
}

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

uint64_t SubSeed(uint64_t seed, std::string_view stream) {
  // FNV-1a over the stream name, mixed with the seed through SplitMix64's finalizer
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : stream) h = (h ^ c) * 1099511628211ull;
  uint64_t z = seed + 0x9E3779B97F4A7C15ull * (h | 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::filesystem::path DataRoot() {
  if (const char* env = std::getenv("HITF_DATA_DIR"); env && *env) {
    std::filesystem::path root(env);
    if (!std::filesystem::is_directory(root / "scenes")) {
      throw InputError(root.string(), "HITF_DATA_DIR", "has no scenes/ folder");
    }
    return root;
  }
  std::filesystem::path root(HITF_SOURCE_ROOT);
  if (!std::filesystem::is_directory(root / "scenes")) {
    throw InputError(root.string(), "", "data folder scenes/ not found; set HITF_DATA_DIR");
  }
  return root;
}

std::string_view ToolVersion() { return HITF_VERSION; }
std::string_view GitRevision() { return internal::kGitRevision; }

}  // namespace hitf
