#include <algorithm>
#include <cctype>
#include <set>
#include <sstream>

#include "reasoning/reasoning.h"
#include "common/enum_table.h"

namespace hitf::reasoning {
namespace {

bool IsSpace(char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; }
char Lower(char c) { return char(std::tolower(static_cast<unsigned char>(c))); }

std::string Trim(std::string_view s) {
  size_t b = 0, e = s.size();
  while (b < e && IsSpace(s[b])) ++b;
  while (e > b && IsSpace(s[e - 1])) --e;
  return std::string(s.substr(b, e - b));
}

std::string ToLower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = Lower(c);
  return out;
}

// a name in comparable form: lower case, '_' and '-' as spaces, single spaces, no wrapping
// quotes, brackets or trailing punctuation
std::string NormalizeName(std::string_view raw) {
  std::string s;
  for (char c : raw) {
    if (c == '_' || c == '-') c = ' ';
    if (IsSpace(c)) {
      if (!s.empty() && s.back() != ' ') s.push_back(' ');
    } else {
      s.push_back(Lower(c));
    }
  }
  auto strip = [](char c) { return c == ' ' || c == '"' || c == '\'' || c == '`' || c == '<' || c == '>' || c == '[' ||
                                   c == ']' || c == '(' || c == ')' || c == '.' || c == ',' || c == ';' || c == ':' ||
                                   c == '!' || c == '*'; };
  size_t b = 0, e = s.size();
  while (b < e && strip(s[b])) ++b;
  while (e > b && strip(s[e - 1])) --e;
  s = s.substr(b, e - b);
  for (const char* article : {"the ", "a ", "an ", "my ", "your "}) {
    if (s.rfind(article, 0) == 0) s = s.substr(std::string_view(article).size());
  }
  return s;
}

// drops markdown emphasis and list/numbering prefixes from one line
std::string CleanLine(std::string_view raw) {
  std::string s;
  for (size_t i = 0; i < raw.size(); ++i) {
    if (raw[i] == '*') continue;  // **bold**, *italic*
    s.push_back(raw[i]);
  }
  s = Trim(s);
  // leading markers: '#', '>', '-', '•', numbering such as "1." "1)" "(1)" "Step 1:"
  bool changed = true;
  while (changed && !s.empty()) {
    changed = false;
    if (s[0] == '#' || s[0] == '>' || s[0] == '-' || s[0] == '+') {
      s = Trim(s.substr(1));
      changed = true;
      continue;
    }
    if (s.rfind("\xE2\x80\xA2", 0) == 0) {  // bullet
      s = Trim(s.substr(3));
      changed = true;
      continue;
    }
    size_t i = s[0] == '(' ? 1 : 0;
    size_t digits = 0;
    while (i + digits < s.size() && std::isdigit(static_cast<unsigned char>(s[i + digits]))) ++digits;
    if (digits > 0 && digits < 3 && i + digits < s.size() && (s[i + digits] == '.' || s[i + digits] == ')' || s[i + digits] == ':')) {
      s = Trim(s.substr(i + digits + 1));
      changed = true;
    }
  }
  return s;
}

// "Label: content" (also "Label - content"); the label compared in lower case
std::optional<std::pair<std::string, std::string>> SplitLabel(const std::string& line) {
  static const char* kLabels[] = {"analysis", "recommendation", "rationale"};
  const std::string lower = ToLower(line);
  for (const char* label : kLabels) {
    const std::string_view l(label);
    if (lower.rfind(l, 0) != 0) continue;
    size_t i = l.size();
    while (i < line.size() && IsSpace(line[i])) ++i;
    if (i < line.size() && (line[i] == ':' || line[i] == '-' || line[i] == '=')) {
      return std::make_pair(std::string(label), Trim(line.substr(i + 1)));
    }
    if (i == line.size()) return std::make_pair(std::string(label), std::string());
  }
  return std::nullopt;
}

// the object part of a recommendation: what follows "next to" up to the end of the clause
std::string ObjectPhrase(const std::string& recommendation) {
  const std::string lower = ToLower(recommendation);
  std::string rest = recommendation;
  if (size_t at = lower.rfind("next to"); at != std::string::npos) rest = recommendation.substr(at + 7);
  else if (size_t beside = lower.rfind("beside"); beside != std::string::npos) rest = recommendation.substr(beside + 6);
  const std::string rest_lower = ToLower(rest);
  size_t cut = rest.size();
  for (const char* stop : {". ", ",", ";", " because ", " since ", " so that ", " as it ", " which ", "\n", " (", " - "}) {
    if (size_t p = rest_lower.find(stop); p != std::string::npos) cut = std::min(cut, p);
  }
  return Trim(rest.substr(0, cut));
}

std::set<std::string> Words(const std::string& normalized) {
  std::set<std::string> out;
  std::istringstream in(normalized);
  for (std::string w; in >> w;) out.insert(w);
  return out;
}

// the answer's non-empty lines, cleaned, without code fences
std::vector<std::string> AnswerLines(std::string_view text) {
  std::vector<std::string> lines;
  std::string line;
  std::istringstream in{std::string(text)};
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (Trim(line).rfind("```", 0) == 0) continue;  // code fences
    line = CleanLine(line);
    if (!line.empty()) lines.push_back(line);
  }
  return lines;
}

// label -> content; a label alone on its line takes the next unlabelled line as its content
std::map<std::string, std::string> LabelledFields(const std::vector<std::string>& lines) {
  std::map<std::string, std::string> fields;
  for (size_t i = 0; i < lines.size(); ++i) {
    auto labelled = SplitLabel(lines[i]);
    if (!labelled || fields.count(labelled->first)) continue;  // the first of each label counts
    std::string content = labelled->second;
    if (content.empty() && i + 1 < lines.size() && !SplitLabel(lines[i + 1])) content = lines[++i];
    fields[labelled->first] = content;
  }
  return fields;
}

struct WordMatch {
  const std::string* match = nullptr;
  bool ambiguous = false;
};

// by words: a desk name all of whose words the phrase holds ("the green mug_green_ceramic one";
// the most words win), else the one desk name holding all of the phrase's words ("green mug" for
// "mug_green_ceramic"); more than one candidate is ambiguous
WordMatch MatchByWords(const std::string& wanted, const std::vector<std::string>& desk_objects) {
  const std::set<std::string> phrase_words = Words(wanted);
  std::vector<std::pair<size_t, const std::string*>> named_in_phrase;
  std::vector<const std::string*> holding_phrase;
  for (const auto& name : desk_objects) {
    const std::set<std::string> w = Words(NormalizeName(name));
    if (w.empty()) continue;
    if (std::includes(phrase_words.begin(), phrase_words.end(), w.begin(), w.end())) {
      named_in_phrase.emplace_back(w.size(), &name);
    } else if (std::includes(w.begin(), w.end(), phrase_words.begin(), phrase_words.end())) {
      holding_phrase.push_back(&name);
    }
  }
  std::sort(named_in_phrase.begin(), named_in_phrase.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  WordMatch m;
  if (!named_in_phrase.empty()) {
    m.ambiguous = named_in_phrase.size() > 1 && named_in_phrase[0].first == named_in_phrase[1].first;
    m.match = named_in_phrase[0].second;
  } else if (!holding_phrase.empty()) {
    m.ambiguous = holding_phrase.size() > 1;
    m.match = holding_phrase[0];
  }
  return m;
}

// close spelling: at most one edit per five characters, the unique best; nullptr if none
const std::string* MatchBySpelling(const std::string& wanted, const std::vector<std::string>& desk_objects) {
  size_t best = std::string::npos, second = std::string::npos;
  const std::string* best_name = nullptr;
  for (const auto& name : desk_objects) {
    const size_t d = EditDistance(wanted, NormalizeName(name));
    if (d < best) {
      second = best;
      best = d;
      best_name = &name;
    } else if (d < second) {
      second = d;
    }
  }
  if (best_name && best <= std::max<size_t>(1, wanted.size() / 5) && best < second) return best_name;
  return nullptr;
}

}  // namespace

constexpr auto kParseErrorKindNames = MakeEnumTable<ParseErrorKind>({{ParseErrorKind::kEmpty, "empty"},
                                                                      {ParseErrorKind::kNoRecommendation, "no_recommendation"},
                                                                      {ParseErrorKind::kNoObjectNamed, "no_object_named"},
                                                                      {ParseErrorKind::kObjectNotOnDesk, "object_not_on_desk"},
                                                                      {ParseErrorKind::kAmbiguous, "ambiguous"}});

std::string_view ParseErrorKindName(ParseErrorKind kind) { return kParseErrorKindNames.Name(kind); }

ParseResult ParseAnswer(std::string_view text, const std::vector<std::string>& desk_objects) {
  ParseResult result;
  const std::vector<std::string> lines = AnswerLines(text);
  if (lines.empty()) {
    result.error = {ParseErrorKind::kEmpty, "the answer has no text"};
    return result;
  }

  std::map<std::string, std::string> fields = LabelledFields(lines);
  std::string recommendation = fields.count("recommendation") ? fields["recommendation"] : "";
  if (recommendation.empty()) {
    // no labelled line: accept a "next to X" anywhere
    for (const auto& l : lines) {
      if (ToLower(l).find("next to") != std::string::npos) recommendation = l;
    }
  }
  if (recommendation.empty()) {
    result.error = {ParseErrorKind::kNoRecommendation, "no 'Recommendation: place next to <OBJECT>' line"};
    return result;
  }

  ParsedAnswer answer;
  // a model's text may be shown on a terminal: no escape sequences
  answer.analysis = WithoutControls(fields.count("analysis") ? fields["analysis"] : "");
  answer.rationale = WithoutControls(fields.count("rationale") ? fields["rationale"] : "");
  answer.recommended_text = ObjectPhrase(recommendation);
  const std::string wanted = NormalizeName(answer.recommended_text);
  if (wanted.empty()) {
    result.error = {ParseErrorKind::kNoObjectNamed, "the recommendation names no object"};
    return result;
  }

  // 1. exact (normalized) name
  for (const auto& name : desk_objects) {
    if (NormalizeName(name) == wanted) {
      answer.next_to = name;
      result.answer = answer;
      return result;
    }
  }
  // 2. by words
  const WordMatch by_words = MatchByWords(wanted, desk_objects);
  if (by_words.ambiguous) {
    result.error = {ParseErrorKind::kAmbiguous, "'" + answer.recommended_text + "' matches several desk objects"};
    return result;
  }
  if (by_words.match) {
    answer.next_to = *by_words.match;
    result.answer = answer;
    return result;
  }
  // 3. close spelling
  if (const std::string* best_name = MatchBySpelling(wanted, desk_objects)) {
    answer.next_to = *best_name;
    result.answer = answer;
    return result;
  }
  result.error = {ParseErrorKind::kObjectNotOnDesk, "'" + answer.recommended_text + "' is not an object on the desk"};
  return result;
}

}  // namespace hitf::reasoning
