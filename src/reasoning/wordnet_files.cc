// WordNet 3.0's file formats (wndb(5WN)), checked strictly before libwordnet reads them.
#include "reasoning/internal/wordnet_files.h"

extern "C" {
#include <wn.h>  // LINEBUF, WORDBUF: libwordnet's buffer sizes
}

#include <algorithm>
#include <cctype>
#include <string>
#include <string_view>
#include <vector>

#include "common/common.h"

namespace hitf::reasoning::internal {
namespace {

// the synset offsets a check has yet to find in a data file, with where they were read
struct PendingOffset {
  uint64_t offset;
  char pos;  // 'n': data.noun, 'v': data.verb
  uint32_t line;
};

// one line's tokens, read left to right; every failure names the file and the line
class LineReader {
 public:
  LineReader(std::string_view text, const std::string& file, size_t line) : rest_(text), file_(file), line_(line) {}

  std::string_view Next(std::string_view what) {
    while (!rest_.empty() && rest_.front() == ' ') rest_.remove_prefix(1);
    const size_t end = std::min(rest_.find(' '), rest_.size());
    if (end == 0) Fail("ends before its " + std::string(what));
    std::string_view token = rest_.substr(0, end);
    rest_.remove_prefix(end);
    return token;
  }
  // a number of exactly `width` digits (0: any width up to 9) in base 10 or 16
  uint64_t Number(std::string_view what, size_t width, int base = 10) {
    const std::string_view token = Next(what);
    const bool width_ok = width ? token.size() == width : token.size() <= 9;
    const bool digits_ok = std::all_of(token.begin(), token.end(), [base](char c) {
      return base == 16 ? std::isxdigit(static_cast<unsigned char>(c)) != 0 : std::isdigit(static_cast<unsigned char>(c)) != 0;
    });
    if (!width_ok || !digits_ok) {
      Fail("its " + std::string(what) + " '" + OneLine(token.substr(0, 40)) + "' is not " +
           (width ? std::to_string(width) + " " : std::string("a number of ")) + (base == 16 ? "hex digits" : "digits"));
    }
    uint64_t value = 0;
    for (char c : token) value = value * uint64_t(base) + uint64_t(std::isdigit(static_cast<unsigned char>(c)) ? c - '0' : std::tolower(c) - 'a' + 10);
    return value;
  }
  char Pos(std::string_view what) {
    const std::string_view token = Next(what);
    if (token.size() != 1 || std::string_view("nvasr").find(token[0]) == std::string_view::npos) {
      Fail("its " + std::string(what) + " '" + OneLine(token.substr(0, 40)) + "' is not one of n, v, a, s, r");
    }
    return token[0];
  }
  std::string_view Rest() const { return rest_; }
  [[noreturn]] void Fail(const std::string& reason) const {
    throw InputError(file_, "line " + std::to_string(line_), reason + " (not a WordNet 3.0 file, or a damaged one)");
  }

 private:
  std::string_view rest_;
  const std::string& file_;
  size_t line_;
};

// a file's lines (without '\n'), each with its byte offset; the license header (lines that start
// with two spaces) is skipped, and `require_header` refuses a file without one
struct TextLine {
  std::string_view text;
  size_t offset, number;
};
std::vector<TextLine> ReadLines(const std::string& bytes, const std::string& file, bool require_header) {
  std::vector<TextLine> lines;
  if (require_header && bytes.rfind("  1 ", 0) != 0) {
    throw InputError(file, "line 1", "does not start with WordNet's license header");
  }
  size_t at = 0, number = 0;
  bool in_header = true;
  while (at < bytes.size()) {
    size_t end = bytes.find('\n', at);
    if (end == std::string::npos) throw InputError(file, "line " + std::to_string(number + 1), "the last line has no newline (a truncated file)");
    ++number;
    const std::string_view text(bytes.data() + at, end - at);
    if (text.size() + 2 > size_t(LINEBUF)) throw InputError(file, "line " + std::to_string(number), "longer than libwordnet's line buffer");
    if (text.find('\0') != std::string_view::npos) throw InputError(file, "line " + std::to_string(number), "holds a NUL byte");
    in_header = in_header && text.rfind("  ", 0) == 0;
    if (!in_header) lines.push_back({text, at, number});
    at = end + 1;
  }
  return lines;
}

// the lemma of an index or exception line, which libwordnet finds by binary search: in byte order
void CheckOrder(std::string_view previous, std::string_view key, const std::string& file, size_t line) {
  if (!previous.empty() && !(previous < key)) {
    throw InputError(file, "line " + std::to_string(line), "'" + OneLine(key.substr(0, 60)) + "' is out of order or repeated (libwordnet finds lines by binary search)");
  }
}

void CheckWord(std::string_view word, LineReader& reader) {
  if (word.size() >= size_t(WORDBUF)) reader.Fail("a word longer than libwordnet's word buffer");
}

// a data file's synset lines: returns their offsets (sorted) and adds each noun and verb pointer
// to `pending`
std::vector<uint64_t> CheckDataBytes(const std::string& bytes, const std::string& file, char pos, std::vector<PendingOffset>& pending) {
  std::vector<uint64_t> starts;
  for (const TextLine& line : ReadLines(bytes, file, true)) {
    LineReader r(line.text, file, line.number);
    if (r.Number("synset offset", 8) != line.offset) r.Fail("its synset offset is not its byte offset");
    r.Number("lexicographer file number", 2);
    const char type = r.Pos("synset type");
    if (type != pos && !(pos == 'a' && type == 's')) r.Fail(std::string("a synset of type '") + type + "' in the file of '" + pos + "'");
    const uint64_t words = r.Number("word count", 2, 16);
    if (words == 0) r.Fail("a synset without words");
    for (uint64_t w = 0; w < words; ++w) {
      CheckWord(r.Next("word"), r);
      r.Number("lex_id", 1, 16);
    }
    const uint64_t pointers = r.Number("pointer count", 3);
    for (uint64_t p = 0; p < pointers; ++p) {
      r.Next("pointer symbol");
      const uint64_t target = r.Number("pointer offset", 8);
      const char target_pos = r.Pos("pointer part of speech");
      r.Number("pointer source/target", 4, 16);
      if (target_pos == 'n' || target_pos == 'v') pending.push_back({target, target_pos, uint32_t(line.number)});
    }
    if (pos == 'v') {
      const uint64_t frames = r.Number("frame count", 2);
      for (uint64_t f = 0; f < frames; ++f) {
        if (r.Next("frame marker") != "+") r.Fail("a verb frame without its '+'");
        r.Number("frame number", 2);
        r.Number("frame word number", 2, 16);
      }
    }
    if (r.Next("gloss") != "|") r.Fail("no '|' before its gloss");
    starts.push_back(line.offset);
  }
  if (starts.empty()) throw InputError(file, "", "holds no synsets (a truncated file)");
  return starts;
}

// an index file's lines; every offset they name goes to `pending`. Returns the offsets of `probe`.
std::vector<uint64_t> CheckIndexBytes(const std::string& bytes, const std::string& file, char pos, std::vector<PendingOffset>& pending,
                                      std::string_view probe) {
  std::string_view previous;
  std::vector<uint64_t> probe_offsets;
  for (const TextLine& line : ReadLines(bytes, file, true)) {
    LineReader r(line.text, file, line.number);
    const std::string_view lemma = r.Next("lemma");
    CheckWord(lemma, r);
    CheckOrder(previous, lemma, file, line.number);
    previous = lemma;
    if (r.Pos("part of speech") != pos) r.Fail("a lemma of another part of speech");
    const uint64_t synsets = r.Number("synset count", 0);
    if (synsets == 0) r.Fail("a lemma without synsets");
    const uint64_t pointers = r.Number("pointer count", 0);
    for (uint64_t p = 0; p < pointers; ++p) r.Next("pointer symbol");
    r.Number("sense count", 0);
    r.Number("tagged sense count", 0);
    for (uint64_t s = 0; s < synsets; ++s) {
      const uint64_t offset = r.Number("synset offset", 8);
      pending.push_back({offset, pos, uint32_t(line.number)});
      if (lemma == probe) probe_offsets.push_back(offset);
    }
    if (r.Rest().find_first_not_of(' ') != std::string_view::npos) r.Fail("more fields than its counts say (a wrong synset or pointer count)");
  }
  return probe_offsets;
}

// an exception list: "inflected base [base...]", in order
void CheckExceptionBytes(const std::string& bytes, const std::string& file) {
  std::string_view previous;
  for (const TextLine& line : ReadLines(bytes, file, false)) {
    LineReader r(line.text, file, line.number);
    const std::string_view inflected = r.Next("inflected form");
    CheckWord(inflected, r);
    CheckWord(r.Next("base form"), r);
    while (r.Rest().find_first_not_of(' ') != std::string_view::npos) CheckWord(r.Next("base form"), r);
    // equal neighbours are allowed here: WordNet lists some forms twice
    if (inflected < previous) {
      throw InputError(file, "line " + std::to_string(line.number), "'" + OneLine(inflected.substr(0, 60)) + "' is out of order (libwordnet finds lines by binary search)");
    }
    previous = inflected;
  }
}

std::string ReadWordNetFile(const std::filesystem::path& path) {
  return ReadFileBounded(path, kMaxWordNetFileBytes, "a WordNet file");
}

}  // namespace

void CheckWordNetText(const std::string& file, const std::string& bytes) {
  const std::string name = std::filesystem::path(file).filename().string();
  std::vector<PendingOffset> pending;
  if (name == "data.noun" || name == "data.verb") CheckDataBytes(bytes, file, name[5], pending);
  else if (name == "index.noun" || name == "index.verb") CheckIndexBytes(bytes, file, name[6], pending, "");
  else if (name == "noun.exc" || name == "verb.exc") CheckExceptionBytes(bytes, file);
  else throw InputError(file, "", "not one of the WordNet files the lexicon reads");
}

void CheckWordNetFolder(const std::filesystem::path& folder) {
  std::vector<PendingOffset> pending;
  const std::vector<uint64_t> nouns = CheckDataBytes(ReadWordNetFile(folder / "data.noun"), (folder / "data.noun").string(), 'n', pending);
  const std::vector<uint64_t> verbs = CheckDataBytes(ReadWordNetFile(folder / "data.verb"), (folder / "data.verb").string(), 'v', pending);
  const std::vector<uint64_t> entity =
      CheckIndexBytes(ReadWordNetFile(folder / "index.noun"), (folder / "index.noun").string(), 'n', pending, "entity");
  CheckIndexBytes(ReadWordNetFile(folder / "index.verb"), (folder / "index.verb").string(), 'v', pending, "");
  CheckExceptionBytes(ReadWordNetFile(folder / "noun.exc"), (folder / "noun.exc").string());
  CheckExceptionBytes(ReadWordNetFile(folder / "verb.exc"), (folder / "verb.exc").string());
  for (const PendingOffset& p : pending) {
    const auto& starts = p.pos == 'n' ? nouns : verbs;
    if (!std::binary_search(starts.begin(), starts.end(), p.offset)) {
      throw InputError((folder / (p.pos == 'n' ? "data.noun" : "data.verb")).string(), "offset " + std::to_string(p.offset),
                       "no synset starts there, yet line " + std::to_string(p.line) + " of the file that names it points to it (a truncated or mismatched file)");
    }
  }
  // the known lookup: WordNet 3.0's root noun
  if (entity.empty() || entity.front() != 1740) {
    throw InputError((folder / "index.noun").string(), "entity", "the root noun 'entity' is missing or not at synset 00001740: not WordNet 3.0");
  }
}

}  // namespace hitf::reasoning::internal
