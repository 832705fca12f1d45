#include "common/common.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>
#include <unordered_set>
#include <vector>
#include <cerrno>
#include <cstring>

namespace hitf {
namespace internal {
extern const char kGitRevision[];  // generated at build time (internal/git_revision.cmake)
}  // namespace internal

InputError::InputError(std::string file, std::string field, std::string reason)
    : std::runtime_error(OneLine(file + ": " + (field.empty() ? "" : field + ": ") + reason)),
      file_(std::move(file)),
      field_(std::move(field)),
      reason_(std::move(reason)) {}

nlohmann::json ParseJsonText(std::string_view text, int max_depth) {
  // the depth is checked as the parser goes (before a deep value exists to be copied or freed), and
  // a key given twice in one object is refused (nlohmann would keep the last one silently)
  std::vector<std::unordered_set<std::string>> keys;
  const nlohmann::json::parser_callback_t limit = [max_depth, &keys](int depth, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    using Event = nlohmann::json::parse_event_t;
    if ((event == Event::object_start || event == Event::array_start) && depth >= max_depth) {
      throw JsonParseFailure("nested deeper than " + std::to_string(max_depth) + " levels", 0);
    }
    if (event == Event::object_start) keys.emplace_back();
    if (event == Event::object_end && !keys.empty()) keys.pop_back();
    if (event == Event::key && !keys.empty() && !keys.back().insert(parsed.get<std::string>()).second) {
      throw JsonParseFailure("the key \"" + OneLine(parsed.get<std::string>().substr(0, 60)) + "\" is given twice in one object", 0);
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

namespace {

std::string Mebibytes(size_t bytes) {
  std::ostringstream out;
  out << double(bytes) / double(1 << 20) << " MiB";
  return out.str();
}

}  // namespace

std::string ReadAllBounded(std::istream& in, const std::string& source, const JsonLimits& limits) {
  // read at most one chunk past the cap (a pipe or /dev/zero has no size to ask for)
  std::string text;
  char chunk[1 << 16];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    text.append(chunk, size_t(in.gcount()));
    if (text.size() > limits.max_file_bytes) {
      throw InputError(source, "", "larger than the input cap of " + Mebibytes(limits.max_file_bytes) +
                                       (limits.raise_hint.empty() ? "" : " (" + limits.raise_hint + ")"));
    }
  }
  if (in.bad()) throw InputError(source, "", "read error");
  return text;
}

void RequireBoundedFile(const std::filesystem::path& path, size_t max_bytes, std::string_view what) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) throw InputError(path.string(), "", "missing " + std::string(what));
  if (!std::filesystem::is_regular_file(status)) {
    throw InputError(path.string(), "", "not a regular file (a folder, a device or a pipe), so it is not read as " + std::string(what));
  }
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw InputError(path.string(), "", "cannot read its size: " + ec.message());
  if (size > max_bytes) {
    throw InputError(path.string(), "", "larger than the cap of " + Mebibytes(max_bytes) + " for " + std::string(what));
  }
}

std::string ReadFileBounded(const std::filesystem::path& path, size_t max_bytes, std::string_view what) {
  RequireBoundedFile(path, max_bytes, what);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "", "cannot open " + std::string(what));
  std::string bytes;
  char chunk[1 << 16];
  // the size was checked, but the file may grow while it is read: the cap holds all the same
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    bytes.append(chunk, size_t(in.gcount()));
    if (bytes.size() > max_bytes) throw InputError(path.string(), "", "grew past the cap of " + Mebibytes(max_bytes) + " while read");
  }
  if (in.bad()) throw InputError(path.string(), "", "read error");
  return bytes;
}

nlohmann::json ReadJsonFile(const std::filesystem::path& path, const JsonLimits& limits) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path.string(), "", "cannot read: it is a folder, not a JSON file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "", "cannot open file");
  const std::string text = ReadAllBounded(in, path.string(), limits);
  try {
    return ParseJsonText(text, limits.max_depth);
  } catch (const JsonParseFailure& e) {
    // the line a person can jump to (where the parser knows it)
    const std::string reason = e.byte() ? "malformed JSON at line " + std::to_string(LineOfByte(text, e.byte())) + ": " + e.what()
                                        : "malformed JSON: " + std::string(e.what());
    throw InputError(path.string(), "", reason);
  }
}

bool ReadLineBounded(std::istream& in, std::string& line, size_t max_bytes, bool& too_long) {
  line.clear();
  too_long = false;
  std::streambuf* buf = in.rdbuf();
  bool any = false;
  try {
    for (int c = buf->sbumpc(); c != std::char_traits<char>::eof(); c = buf->sbumpc()) {
      any = true;
      if (c == '\n') return true;
      if (line.size() < max_bytes) line.push_back(char(c));
      else too_long = true;  // the rest of the line is read and dropped, never held
    }
  } catch (const std::ios_base::failure&) {
    // libstdc++'s file buffer throws on a read error (EIO, EISDIR); the stream reports it instead
    in.setstate(std::ios::badbit);
    return false;
  }
  in.setstate(std::ios::eofbit);
  return any;
}

InputError LineTooLongError(const std::string& where, const JsonLimits& limits) {
  return InputError(where, "", "line longer than the input cap of " + Mebibytes(limits.max_line_bytes) +
                                   (limits.raise_hint.empty() ? "" : " (" + limits.raise_hint + ")"));
}

nlohmann::json ParseJsonLine(std::string_view line, const std::string& where, const JsonLimits& limits) {
  if (line.size() > limits.max_line_bytes) throw LineTooLongError(where, limits);
  try {
    return ParseJsonText(line, limits.max_depth);
  } catch (const JsonParseFailure& e) {
    throw InputError(where, "", std::string("malformed JSON: ") + e.what());
  }
}

void ForEachJsonLine(const std::filesystem::path& path, std::string_view what,
                     const std::function<void(const nlohmann::json& value, const std::string& where)>& on_line,
                     const JsonLimits& limits) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw InputError(path.string(), "", "cannot read " + std::string(what) + ": it is a folder");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "", "cannot open " + std::string(what));
  std::string line;
  bool too_long = false;
  int number = 1;
  for (; ReadLineBounded(in, line, limits.max_line_bytes, too_long); ++number) {
    const std::string where = path.string() + ":" + std::to_string(number);
    if (too_long) throw LineTooLongError(where, limits);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    on_line(ParseJsonLine(line, where, limits), where);
  }
  if (in.bad()) throw InputError(path.string() + ":" + std::to_string(number), "", "read error in " + std::string(what));
}

std::string JsonText(const nlohmann::json& value, int indent) {
  return value.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

bool IsValidUtf8(std::string_view text) {
  size_t i = 0;
  const size_t n = text.size();
  while (i < n) {
    const auto c = static_cast<unsigned char>(text[i]);
    size_t extra = 0;
    uint32_t code = 0, min = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xE0) == 0xC0) {
      extra = 1, code = c & 0x1F, min = 0x80;
    } else if ((c & 0xF0) == 0xE0) {
      extra = 2, code = c & 0x0F, min = 0x800;
    } else if ((c & 0xF8) == 0xF0) {
      extra = 3, code = c & 0x07, min = 0x10000;
    } else {
      return false;
    }
    if (i + extra >= n) return false;  // truncated sequence
    for (size_t k = 1; k <= extra; ++k) {
      const auto d = static_cast<unsigned char>(text[i + k]);
      if ((d & 0xC0) != 0x80) return false;
      code = (code << 6) | (d & 0x3F);
    }
    if (code < min || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) return false;
    i += extra + 1;
  }
  return true;
}

std::string WithoutControls(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == 0xC2 && i + 1 < text.size() && static_cast<unsigned char>(text[i + 1]) >= 0x80 && static_cast<unsigned char>(text[i + 1]) <= 0x9F) {
      out.push_back('?');  // a C1 control in UTF-8
      ++i;
    } else if ((c < 0x20 && c != '\n' && c != '\t') || c == 0x7F) {
      out.push_back('?');
    } else {
      out.push_back(text[i]);
    }
  }
  return out;
}

std::string OneLine(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '\n' || c == '\r' || c == '\t') {
      if (!out.empty() && out.back() != ' ') out.push_back(' ');
    } else if (c < 0x20 || c == 0x7F) {
      out.push_back('?');
    } else {
      out.push_back(ch);
    }
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

bool IsSafeFileName(std::string_view name, size_t max_length) {
  if (name.empty() || name.size() > max_length || name[0] == '.') return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
  });
}

std::filesystem::path SafeChildPath(const std::filesystem::path& folder, std::string_view name, std::string_view what) {
  if (!IsSafeFileName(name, kMaxJoinedFileName)) {
    throw InputError(std::string(what), "", "'" + OneLine(name.substr(0, 120)) + "' cannot name a file: " + std::string(kSafeFileNameRule));
  }
  return folder / std::string(name);
}

bool FolderOfFileWritable(const std::filesystem::path& file) {
  const std::filesystem::path folder = file.parent_path().empty() ? std::filesystem::path(".") : file.parent_path();
  return access(folder.c_str(), W_OK) == 0;
}

void RequireCreatableFile(const std::filesystem::path& path, std::string_view what) {
  std::error_code ec;
  const std::string name = path.string(), kind(what);
  if (std::filesystem::is_directory(path, ec)) throw InputError(name, "", "is a folder, not " + kind);
  if (std::filesystem::exists(path, ec)) return;
  const std::filesystem::path folder = path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
  if (!std::filesystem::is_directory(folder, ec)) throw InputError(name, "", "the folder for " + kind + " does not exist");
  if (!FolderOfFileWritable(path)) throw InputError(name, "", "the folder for " + kind + " is not writable");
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
