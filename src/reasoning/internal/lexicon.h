// WordNet (Debian's wordnet-base through libwordnet) as the embedded reasoner needs it: a name's
// noun senses with their hypernym closure and the content words of their glosses. Private to
// src/reasoning.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace hitf::reasoning::internal {

/// One noun sense of a name's head, in WordNet's order (most frequent first).
struct LexicalSense {
  uint32_t synset = 0;
  int domain = 0;                          // its lexicographer file (noun.artifact, noun.food, noun.plant, ...)
  std::vector<uint32_t> closure;           // the sense and every hypernym above it (sorted)
  std::vector<std::string> gloss_words;    // content words of its gloss, base forms (sorted, unique)
  std::vector<std::string> parent_gloss_words;  // those of its direct hypernyms' glosses
};

/// What WordNet says about an object name.
struct LexicalEntry {
  std::vector<std::string> words;      // the name, lowercased, split on spaces, '_' and '-'
  std::string lemma;                   // the longest ending found in WordNet ("tennis_ball"); "" if none
  std::vector<std::string> modifiers;  // the words before the lemma (all but the last if no lemma)
  std::vector<uint32_t> synsets;       // hypernym closure of every noun sense, senses included (sorted)
  std::vector<LexicalSense> senses;    // each noun sense (the name's own words left out of its glosses)
  std::vector<int> sense_domains;      // senses[i].domain, for each i
};

/// The WordNet noun database, opened once per process. Lookups are cached and are thread-safe
/// (libwordnet keeps global state; one process-wide lock guards every call into it).
class Lexicon {
 public:
  /// The lexicon of WordNet at libwordnet's path ($WNSEARCHDIR, else /usr/share/wordnet): one
  /// instance per folder, shared by every caller with its caches; InputError naming the folder
  /// and the package (wordnet-base) when it is missing.
  static std::shared_ptr<Lexicon> Open();
  /// The entry for an object name (cached).
  const LexicalEntry& Lookup(std::string_view name);
  /// The first word of a synset ("writing_implement"), for explanations.
  std::string SynsetName(uint32_t offset);
  /// How many synsets lie on or above `offset` in the hypernym graph (a depth: more is more specific).
  size_t Depth(uint32_t offset);
  /// The noun lemma a word resolves to ("pens" -> "pen"), or "" when WordNet lacks it.
  std::string NounLemma(std::string_view word);
  /// True if some sense of `word` (as a noun) has `ancestor_lemma`'s first sense above it.
  bool IsA(std::string_view word, std::string_view ancestor_lemma);
  /// Which folder the database was read from.
  const std::string& folder() const { return folder_; }

 private:
  explicit Lexicon(std::string folder) : folder_(std::move(folder)) {}
  LexicalEntry Resolve(std::string_view name);
  const std::vector<uint32_t>& Closure(uint32_t offset);  // caller holds the lock
  std::string folder_;
  std::unordered_map<std::string, std::unique_ptr<LexicalEntry>> entries_;
  std::unordered_map<uint32_t, std::vector<uint32_t>> closures_;
  std::unordered_map<uint32_t, std::string> glosses_;
  std::unordered_map<uint32_t, std::vector<uint32_t>> parents_;  // direct hypernyms
  std::unordered_map<uint32_t, int> domains_;                    // lexicographer file numbers
  std::unordered_map<std::string, std::string> base_forms_;  // gloss word -> base form
  std::unordered_map<uint32_t, std::string> synset_names_;
};

}  // namespace hitf::reasoning::internal
