// hitf_common: small pieces every module shares — input errors that name the file, field and
// reason; strict JSON reading; seed splitting; locating the shipped data (scenes/, assets/).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <istream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace hitf {

/// Bad user input (scene, profile, script, config, database, answer). The message has the form
/// "FILE: FIELD: REASON" so a CLI can print it as one line and exit 2.
class InputError : public std::runtime_error {
 public:
  InputError(std::string file, std::string field, std::string reason);
  const std::string& file() const { return file_; }
  const std::string& field() const { return field_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string file_, field_, reason_;
};

/// How deep JSON input may nest (objects and arrays); deeper input is refused, not parsed.
constexpr int kMaxJsonDepth = 64;

/// Caps on JSON input, checked before anything is parsed: a JSON file (profile, script, config,
/// manifest, a single query) may hold at most `max_file_bytes`, one line of a JSONL stream (queries,
/// replay files, the text benchmark) at most `max_line_bytes`, and either may nest `max_depth`
/// levels. The defaults (64 MiB, 16 MiB, 64) are far above any input this project ships; the
/// subcommands that read user JSON take `--max-input-mb N`, which sets both byte caps to N MiB.
struct JsonLimits {
  size_t max_file_bytes = size_t(64) << 20;
  size_t max_line_bytes = size_t(16) << 20;
  int max_depth = kMaxJsonDepth;
  std::string raise_hint;  // how the caller may raise the caps, for the message ("--max-input-mb sets it")
};

/// Why a JSON text could not be parsed: the reason and the byte offset where it was found.
class JsonParseFailure : public std::runtime_error {
 public:
  JsonParseFailure(const std::string& reason, size_t byte) : std::runtime_error(reason), byte_(byte) {}
  size_t byte() const { return byte_; }

 private:
  size_t byte_;
};
/// Parses JSON input strictly: malformed text, a number out of the double range ("1e400") and
/// nesting deeper than `max_depth` all throw JsonParseFailure (never a library exception, never a
/// crash on hostile depth). Every reader of user input parses through this.
nlohmann::json ParseJsonText(std::string_view text, int max_depth = kMaxJsonDepth);
/// The 1-based line of byte offset `byte` in `text`.
int LineOfByte(std::string_view text, size_t byte);

/// Reads and parses a JSON file. Throws InputError naming the file (and the line for syntax
/// errors) when it is missing, a folder, unreadable, larger than `limits.max_file_bytes` or
/// malformed (ParseJsonText's rules).
nlohmann::json ReadJsonFile(const std::filesystem::path& path, const JsonLimits& limits = {});
/// All of a file that is not JSON (an MJCF, a WordNet file) as bytes: InputError naming the file
/// when it is missing, not a regular file (a folder, a device such as /dev/zero, a FIFO) or larger
/// than `max_bytes` (`what` names the input in the message). Links are followed to their target.
std::string ReadFileBounded(const std::filesystem::path& path, size_t max_bytes, std::string_view what);
/// Checks what ReadFileBounded checks without reading: a regular file of at most `max_bytes`.
void RequireBoundedFile(const std::filesystem::path& path, size_t max_bytes, std::string_view what);
/// All of `in` as text, at most `limits.max_file_bytes` of it; InputError naming `source` past the
/// cap or on a read error.
std::string ReadAllBounded(std::istream& in, const std::string& source, const JsonLimits& limits = {});
/// Parses one JSONL line (`where` = "source:line") under `limits.max_line_bytes` and the depth cap;
/// throws InputError naming `where`.
nlohmann::json ParseJsonLine(std::string_view line, const std::string& where, const JsonLimits& limits = {});

/// The error for a JSONL line longer than `limits.max_line_bytes`, naming `where`.
InputError LineTooLongError(const std::string& where, const JsonLimits& limits);
/// Reads one line of `in` (without its '\n') into `line`, holding at most `max_bytes` of it:
/// `too_long` says the rest was read and dropped. Returns false at the end of input.
bool ReadLineBounded(std::istream& in, std::string& line, size_t max_bytes, bool& too_long);

/// Reads a JSONL file, calling `on_line(value, where)` for each non-blank line in order, with
/// `where` = "path:line". Throws InputError naming the file when it is a folder or cannot be opened (as `what`)
/// and the file and line when a line is malformed JSON or too long; `on_line`'s own InputErrors pass through.
void ForEachJsonLine(const std::filesystem::path& path, std::string_view what,
                     const std::function<void(const nlohmann::json& value, const std::string& where)>& on_line,
                     const JsonLimits& limits = {});

/// JSON as text for output: bytes that are not valid UTF-8 (an id in a foreign database, a
/// model's reply) become U+FFFD instead of failing the dump. `indent` as nlohmann's dump.
std::string JsonText(const nlohmann::json& value, int indent = -1);
/// Whether `text` is well-formed UTF-8 (no overlong forms, surrogates or bytes past U+10FFFF).
bool IsValidUtf8(std::string_view text);
/// `text` on one line: CR, LF and tabs become spaces (runs of them one space) and other control
/// bytes become '?', so an error message from a library (SQLite, MuJoCo) prints as one line.
std::string OneLine(std::string_view text);
/// `text` safe to print on a terminal: control bytes but newline and tab, DEL and the C1 controls
/// (U+0080-U+009F, which include the CSI that starts an escape sequence) become '?'. For the text a
/// policy or a model writes (its analysis and rationale), which may be shown.
std::string WithoutControls(std::string_view text);

/// The one rule for names that become file names (users, episodes, scenes, lighting presets,
/// anything read from input): 1-`max_length` ASCII letters, digits, '_', '-' or '.', not
/// starting with '.', so no separator, no "..", no hidden file and nothing absolute. Input names
/// are held to 100 characters, so the file names built from them fit kMaxJoinedFileName.
bool IsSafeFileName(std::string_view name, size_t max_length = 100);
/// The longest file name built from input names (a file system's NAME_MAX).
constexpr size_t kMaxJoinedFileName = 255;
/// The reason IsSafeFileName gives, for error messages.
constexpr std::string_view kSafeFileNameRule =
    "must be 1-100 letters, digits, '_', '-' or '.' (it names files), not starting with '.'";
/// `folder / name` after checking the built file name `name` by IsSafeFileName (up to
/// kMaxJoinedFileName characters); every writer builds its paths from input names through this.
/// Throws InputError(`what`, "", reason) for an unsafe name.
std::filesystem::path SafeChildPath(const std::filesystem::path& folder, std::string_view name, std::string_view what);

/// Whether this process may create files in the folder that holds `file` ("." for a bare name).
bool FolderOfFileWritable(const std::filesystem::path& file);
/// Checks, without creating it, that a file can be made at `path` later: it is not a folder and
/// its folder exists and is writable. InputError naming the path and `what` otherwise. For
/// outputs that are created only when there is something to store.
void RequireCreatableFile(const std::filesystem::path& path, std::string_view what);


/// A JSON object being read strictly: every accessor names `file` and the dotted field path in
/// its InputError, and `RejectUnknownKeys` refuses keys the reader does not know.
class JsonReader {
 public:
  /// `where` is the dotted path of `value` inside the file ("" for the root).
  JsonReader(const nlohmann::json& value, std::string file, std::string where = "");
  /// The reader keeps a reference: it must not outlive `value`, so temporaries are refused.
  JsonReader(nlohmann::json&&, std::string, std::string = "") = delete;

  const nlohmann::json& value() const { return value_; }
  const std::string& file() const { return file_; }
  bool Has(std::string_view key) const;
  /// Throws unless the value is an object whose keys are all in `allowed`.
  void RejectUnknownKeys(std::initializer_list<std::string_view> allowed) const;
  /// A child reader for `key` (required) or an array element.
  JsonReader Child(std::string_view key) const;
  JsonReader Element(size_t index) const;
  /// Required typed fields; throw InputError on absence or wrong type.
  std::string String(std::string_view key) const;
  double Number(std::string_view key) const;
  int64_t Integer(std::string_view key) const;
  bool Bool(std::string_view key) const;
  /// Optional typed fields with a default.
  std::string String(std::string_view key, std::string_view fallback) const;
  double Number(std::string_view key, double fallback) const;
  int64_t Integer(std::string_view key, int64_t fallback) const;
  bool Bool(std::string_view key, bool fallback) const;
  /// A required array of exactly `n` numbers (n = 0: any length) into `out`.
  std::vector<double> Numbers(std::string_view key, size_t n = 0) const;
  /// Throws an InputError for `key` with `reason` (for checks the caller does itself).
  [[noreturn]] void Fail(std::string_view key, std::string_view reason) const;
  /// The dotted path of `key` under this reader ("objects[3].color").
  std::string PathOf(std::string_view key) const;

 private:
  const nlohmann::json& Get(std::string_view key) const;
  const nlohmann::json& value_;
  std::string file_, where_;
};

/// Levenshtein distance between two byte strings (for "did you mean" hints and fuzzy matching).
size_t EditDistance(std::string_view a, std::string_view b);

/// Joins names with ", " (for "valid: a, b, c" in error messages).
std::string JoinNames(const std::vector<std::string>& names);
/// The keys of a map, in its order.
template <typename Map>
std::vector<std::string> KeysOf(const Map& map) {
  std::vector<std::string> keys;
  for (const auto& entry : map) keys.push_back(entry.first);
  return keys;
}

/// Derives an independent sub-seed for the named stream (module) from an episode seed, so each
/// component owns its RNG and adding a consumer does not shift the others. Pure and stable.
uint64_t SubSeed(uint64_t seed, std::string_view stream);

/// The folder holding the shipped data (`scenes/`, `assets/`): $HITF_DATA_DIR if set, else the
/// source tree the binary was built from. Throws InputError if neither has `scenes/`.
std::filesystem::path DataRoot();

/// Version of HITF-Sim and the git revision it was built from ("unknown" outside git).
std::string_view ToolVersion();
std::string_view GitRevision();

}  // namespace hitf
