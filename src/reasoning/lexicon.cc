// The only file that calls libwordnet (wordnet_files.cc includes wn.h for its buffer sizes only).
extern "C" {
#include <wn.h>
}

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>

#include "common/common.h"
#include "reasoning/internal/lexicon.h"
#include "reasoning/internal/wordnet_files.h"

namespace hitf::reasoning::internal {
namespace {

// libwordnet keeps its open files and result buffers in globals; every call into it goes through
// this one process-wide lock. That, and the one lexicon per folder below, are the only process
// state in this module, owed to the C library.
std::mutex& WordNetLock() {
  static std::mutex lock;
  return lock;
}

// The lexicon opened on each folder, shared by every caller for the process's life: its caches are
// pure functions of the database, so a policy made afresh per run need not fill them again.
std::map<std::string, std::shared_ptr<Lexicon>>& OpenLexicons() {
  static std::map<std::string, std::shared_ptr<Lexicon>> lexicons;
  return lexicons;
}

// function words and gloss boilerplate that say nothing about what a thing is or does
const std::set<std::string, std::less<>> kStopwords = {
    "a", "an", "the", "of", "for", "to", "in", "on", "at", "by", "with", "from", "into", "onto", "and", "or",
    "that", "which", "who", "whom", "whose", "is", "are", "be", "been", "being", "was", "were", "it", "its",
    "as", "than", "then", "there", "this", "these", "those", "such", "some", "any", "all", "each", "other",
    "usually", "often", "especially", "typically", "generally", "something", "someone", "one", "ones", "two",
    "used", "use", "using", "having", "has", "have", "made", "make", "small", "large", "very", "also", "not",
    "etc", "kind", "type", "sort", "form", "part", "piece", "thing", "object", "device", "consisting", "consist",
    "can", "may", "more", "most", "much", "many", "when", "where", "while", "like", "about", "over", "under",
    "up", "out", "off", "so", "but", "if", "them", "they", "their", "your", "you", "his", "her", "him", "she", "he"};

std::vector<std::string> SplitName(std::string_view name) {
  std::vector<std::string> words;
  std::string current;
  for (char c : name) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (c == ' ' || c == '_' || c == '-' || c == '\t') {
      if (!current.empty()) words.push_back(current);
      current.clear();
    } else {
      current.push_back(char(std::tolower(u)));
    }
  }
  if (!current.empty()) words.push_back(current);
  return words;
}

// the index entry of a noun (or of its base form: "pens" -> "pen"); caller holds the lock
IndexPtr FindNoun(const std::string& word) {
  if (word.empty() || word.size() > 200) return nullptr;
  std::string buffer = word;
  if (IndexPtr idx = index_lookup(buffer.data(), NOUN)) return idx;
  for (char* base = morphstr(buffer.data(), NOUN); base; base = morphstr(nullptr, NOUN)) {
    std::string b = base;
    if (IndexPtr idx = index_lookup(b.data(), NOUN)) return idx;
  }
  return nullptr;
}

std::string BaseFormUncached(const std::string& word) {
  std::string buffer = word;
  if (char* b = morphstr(buffer.data(), NOUN)) return b;
  buffer = word;
  if (char* b = morphstr(buffer.data(), VERB)) return b;
  return word;
}

// the content words of a gloss, without its quoted examples; base forms are memoized in `bases`
void AddGlossWords(const std::string& gloss, std::set<std::string>& out, std::unordered_map<std::string, std::string>& bases) {
  auto BaseForm = [&](const std::string& word) -> const std::string& {
    auto it = bases.find(word);
    if (it == bases.end()) it = bases.emplace(word, BaseFormUncached(word)).first;
    return it->second;
  };
  std::string definition;
  bool quoted = false;
  for (char c : gloss) {
    if (c == '"') quoted = !quoted;
    else if (!quoted) definition.push_back(c);
  }
  std::string word;
  auto flush = [&] {
    if (word.size() >= 3 && !kStopwords.count(word)) {
      std::string base = BaseForm(word);
      if (!kStopwords.count(base)) out.insert(base);
    }
    word.clear();
  };
  for (char c : definition) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (std::isalpha(u)) word.push_back(char(std::tolower(u)));
    else flush();
  }
  flush();
}

}  // namespace

std::shared_ptr<Lexicon> Lexicon::Open() {
  std::lock_guard<std::mutex> lock(WordNetLock());
  std::string folder = "/usr/share/wordnet";
  if (const char* env = std::getenv("WNSEARCHDIR"); env && *env) folder = env;
  std::error_code ec;
  if (!std::filesystem::exists(std::filesystem::path(folder) / "data.noun", ec)) {
    throw InputError(folder, "data.noun",
                     "WordNet database not found (install the Debian package wordnet-base, or point WNSEARCHDIR at a WordNet 3.0 dict folder)");
  }
  auto& shared = OpenLexicons()[folder];
  if (shared) return shared;
  // libwordnet trusts its files; they are checked whole before it reads any (once per process)
  CheckWordNetFolder(folder);
  if (!OpenDB && wninit() != 0) throw InputError(folder, "", "libwordnet could not open the WordNet database");
  shared = std::shared_ptr<Lexicon>(new Lexicon(folder));
  return shared;
}

const std::vector<uint32_t>& Lexicon::Closure(uint32_t offset) {
  if (auto it = closures_.find(offset); it != closures_.end()) return it->second;
  // entered before recursing, so a cycle in a damaged database ends at this synset instead of
  // recursing forever (WordNet's noun hierarchy itself has none); replaced by the full closure below
  closures_[offset] = {offset};
  std::set<uint32_t> all = {offset};
  std::vector<uint32_t> parents;
  if (SynsetPtr s = read_synset(NOUN, long(offset), const_cast<char*>(""))) {
    for (int p = 0; p < s->ptrcount; ++p) {
      if ((s->ptrtyp[p] == HYPERPTR || s->ptrtyp[p] == INSTANCE) && s->ppos[p] == NOUN) parents.push_back(uint32_t(s->ptroff[p]));
    }
    glosses_[offset] = s->defn ? s->defn : "";
    parents_[offset] = parents;
    domains_[offset] = s->fnum;
    free_synset(s);
  }
  for (uint32_t parent : parents) {
    const auto& up = Closure(parent);
    all.insert(up.begin(), up.end());
  }
  auto& result = closures_[offset];
  result.assign(all.begin(), all.end());
  return result;
}

LexicalEntry Lexicon::Resolve(std::string_view name) {
  LexicalEntry entry;
  entry.words = SplitName(name);
  const size_t n = entry.words.size();
  IndexPtr found = nullptr;
  size_t start = n;
  // the longest ending that WordNet knows ("cutting board"), also written as one word ("wineglass")
  for (size_t i = 0; i < n && !found; ++i) {
    std::string joined, glued;
    for (size_t k = i; k < n; ++k) {
      joined += (k > i ? "_" : "") + entry.words[k];
      glued += entry.words[k];
    }
    found = FindNoun(joined);
    if (!found && n - i > 1) found = FindNoun(glued);
    if (found) start = i;
  }
  if (!found) {
    if (n > 1) entry.modifiers.assign(entry.words.begin(), entry.words.end() - 1);
    return entry;
  }
  entry.lemma = found->wd;
  entry.modifiers.assign(entry.words.begin(), entry.words.begin() + long(start));
  std::set<uint32_t> synsets;
  for (int i = 0; i < found->off_cnt; ++i) {
    const auto offset = uint32_t(found->offset[i]);
    LexicalSense sense;
    sense.synset = offset;
    sense.closure = Closure(offset);
    sense.domain = domains_[offset];
    std::set<std::string> own, own_parent;
    AddGlossWords(glosses_[offset], own, base_forms_);
    for (uint32_t parent : parents_[offset]) AddGlossWords(glosses_[parent], own_parent, base_forms_);
    // the name's own words say nothing beyond the lemma itself
    for (const auto& w : entry.words) own.erase(w), own_parent.erase(w);
    for (const auto& w : own) own_parent.erase(w);
    synsets.insert(sense.closure.begin(), sense.closure.end());
    entry.sense_domains.push_back(sense.domain);
    sense.gloss_words.assign(own.begin(), own.end());
    sense.parent_gloss_words.assign(own_parent.begin(), own_parent.end());
    entry.senses.push_back(std::move(sense));
  }
  free_index(found);
  entry.synsets.assign(synsets.begin(), synsets.end());
  return entry;
}

const LexicalEntry& Lexicon::Lookup(std::string_view name) {
  std::lock_guard<std::mutex> lock(WordNetLock());
  std::string key(name);
  auto it = entries_.find(key);
  if (it == entries_.end()) it = entries_.emplace(key, std::make_unique<LexicalEntry>(Resolve(name))).first;
  return *it->second;
}

std::string Lexicon::SynsetName(uint32_t offset) {
  std::lock_guard<std::mutex> lock(WordNetLock());
  if (auto it = synset_names_.find(offset); it != synset_names_.end()) return it->second;
  std::string out;
  if (SynsetPtr s = read_synset(NOUN, long(offset), const_cast<char*>(""))) {
    if (s->wcount > 0) out = s->words[0];
    free_synset(s);
  }
  std::replace(out.begin(), out.end(), '_', ' ');
  return synset_names_[offset] = out;
}

size_t Lexicon::Depth(uint32_t offset) {
  std::lock_guard<std::mutex> lock(WordNetLock());
  return Closure(offset).size();
}

std::string Lexicon::NounLemma(std::string_view word) {
  std::lock_guard<std::mutex> lock(WordNetLock());
  IndexPtr idx = FindNoun(std::string(word));
  if (!idx) return "";
  std::string lemma = idx->wd;
  free_index(idx);
  return lemma;
}

bool Lexicon::IsA(std::string_view word, std::string_view ancestor_lemma) {
  std::lock_guard<std::mutex> lock(WordNetLock());
  IndexPtr ancestor = FindNoun(std::string(ancestor_lemma));
  if (!ancestor) return false;
  const auto target = uint32_t(ancestor->offset[0]);
  free_index(ancestor);
  IndexPtr idx = FindNoun(std::string(word));
  if (!idx) return false;
  bool is_a = false;
  for (int i = 0; i < idx->off_cnt && !is_a; ++i) {
    const auto& up = Closure(uint32_t(idx->offset[i]));
    is_a = std::binary_search(up.begin(), up.end(), target);
  }
  free_index(idx);
  return is_a;
}

}  // namespace hitf::reasoning::internal
