// The check of a WordNet dict folder before libwordnet reads it. libwordnet trusts its files: an
// index line with a wrong pointer count or an offset past the end crashes it, random bytes make it
// exit without a word, and a truncated data file silently changes its answers. So every file the
// lexicon reads through it is checked whole, once per process, and a damaged one is refused with an
// InputError naming the file and the line. Private to src/reasoning.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

namespace hitf::reasoning::internal {

/// The largest WordNet file read (WordNet 3.0's largest, data.noun, is 15 MB).
constexpr size_t kMaxWordNetFileBytes = size_t(64) << 20;

/// Checks the files of `folder` that the lexicon reads through libwordnet (index.noun, index.verb,
/// data.noun, data.verb, noun.exc, verb.exc) and throws InputError(file, "line N", reason) at the
/// first defect: a file that is missing, not a regular file or larger than kMaxWordNetFileBytes; a
/// line longer than libwordnet's buffer or not in WordNet 3.0's format; an index offset or a noun
/// or verb pointer that is not the start of a synset line of its data file; index or exception
/// lines out of order (libwordnet finds them by binary search); a data file without WordNet's
/// license header; and an index without the noun "entity" at the root synset.
void CheckWordNetFolder(const std::filesystem::path& folder);

/// The same checks of one file's text alone (`file` names it: "index.noun", "data.verb",
/// "noun.exc", ...), the offsets it points to left unresolved: for the fuzz target.
void CheckWordNetText(const std::string& file, const std::string& bytes);

}  // namespace hitf::reasoning::internal
