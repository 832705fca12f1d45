// The embedded reasoner's features: what WordNet and the attribute vocabulary say about a name
// and its tags, as (family, value) features.
#include <algorithm>
#include <cctype>

#include "reasoning/internal/embedded.h"

namespace hitf::reasoning::internal {
namespace {

// families with the accuracy assumed before the evidence can tell, and how their features vote
struct FamilyPriorVote {
  const char* name;
  double accuracy;
  Vote vote;
};
// "identity" must stay first (FeatureSpace::identity() is 0)
constexpr FamilyPriorVote kFamilies[] = {
    {"identity", 1.0, Vote::kBest}, {"semantic", 0.6, Vote::kBest}, {"category", 0.6, Vote::kBest},
    {"function", 0.5, Vote::kBest}, {"gloss", 0.4, Vote::kMean},    {"color", 0.4, Vote::kBest},
    {"material", 0.4, Vote::kBest}, {"shape", 0.3, Vote::kBest},    {"size", 0.25, Vote::kBest},
    {"state", 0.25, Vote::kBest},   {"modifier", 0.3, Vote::kBest}};
constexpr double kOtherTagPrior = 0.3;
constexpr double kModifierKindWeight = 0.3;  // a noun in front of the head, as a kind, against the head's own
constexpr uint32_t kSynsetBit = 0x80000000u;

std::string Lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string Normalized(std::string s) {
  s = Lower(std::move(s));
  std::replace(s.begin(), s.end(), '_', ' ');
  std::replace(s.begin(), s.end(), '-', ' ');
  std::string out;
  for (char c : s) {
    if (c == ' ' && (out.empty() || out.back() == ' ')) continue;
    out.push_back(c);
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

// the name without an instance number ("cup 2" is a cup)
std::string WithoutInstanceNumber(std::string name) {
  if (const auto space = name.find_last_of(' '); space != std::string::npos && space + 1 < name.size() &&
      name.find_first_not_of("0123456789", space + 1) == std::string::npos) {
    name.resize(space);
  }
  return name;
}

// adds a feature, or raises its weight to `w` if it is already there with less
void KeepLargest(std::map<Feature, double>& features, Feature f, double w) {
  auto [it, inserted] = features.emplace(f, w);
  if (!inserted) it->second = std::max(it->second, w);
}

}  // namespace

ModifierVocabulary ModifierVocabulary::Load() {
  ModifierVocabulary v;
  // colour and material words (with synonyms and adjectives) are the attribute head's
  const auto& attributes = AttributeVocabulary::Shipped();
  v.colors = attributes.colors;
  v.materials = attributes.materials;
  const auto modifiers_path = DataRoot() / "assets" / "vocab" / "modifiers.json";
  const auto modifiers = ReadJsonFile(modifiers_path);
  JsonReader r(modifiers, modifiers_path.string());
  r.RejectUnknownKeys({"_doc", "color_synonyms", "material_adjectives", "size_words", "state_words"});
  for (const char* key : {"size_words", "state_words"}) {
    const auto child = r.Child(key);
    if (!child.value().is_array()) r.Fail(key, "must be an array of words");
    for (size_t i = 0; i < child.value().size(); ++i) {
      if (!child.value()[i].is_string()) r.Fail(key, "must be an array of words");
      (std::string(key) == "size_words" ? v.sizes : v.states).insert(child.value()[i].get<std::string>());
    }
  }
  return v;
}

FeatureSpace::FeatureSpace(std::shared_ptr<Lexicon> lexicon, ModifierVocabulary vocabulary)
    : lexicon_(std::move(lexicon)), vocabulary_(std::move(vocabulary)) {
  for (const auto& f : kFamilies) Family(f.name);
  Value("");  // value 0 of family 0 stays unused: feature 0 means "no feature"
}

uint32_t FeatureSpace::Family(const std::string& family) {
  if (auto it = family_ids_.find(family); it != family_ids_.end()) return it->second;
  const auto id = uint32_t(family_names_.size());
  family_names_.push_back(family);
  double prior = kOtherTagPrior;
  Vote vote = Vote::kBest;
  for (const auto& f : kFamilies) {
    if (family == f.name) prior = f.accuracy, vote = f.vote;
  }
  family_priors_.push_back(prior);
  family_votes_.push_back(vote);
  family_ids_.emplace(family, id);
  return id;
}

uint32_t FeatureSpace::Value(const std::string& value) {
  if (auto it = value_ids_.find(value); it != value_ids_.end()) return it->second;
  const auto id = uint32_t(value_names_.size());
  value_names_.push_back(value);
  value_ids_.emplace(value, id);
  return id;
}

size_t FeatureSpace::Specificity(Feature f) {
  const uint32_t v = uint32_t(f);
  return (v & kSynsetBit) ? lexicon_->Depth(v & ~kSynsetBit) : 0;
}

std::string FeatureSpace::FamilyLabel(const std::string& family) {
  if (family == "semantic") return "kind of object";
  if (family == "gloss") return "what things are for (WordNet definitions)";
  if (family == "identity") return "object";
  return family;
}

std::string FeatureSpace::BaseForm(const std::string& word) {
  const std::string lemma = lexicon_->NounLemma(word);
  return lemma.empty() || lemma.find('_') != std::string::npos ? word : lemma;
}

std::string FeatureSpace::ModifierFamily(const std::string& word, std::string& value) {
  if (auto it = vocabulary_.colors.find(word); it != vocabulary_.colors.end()) return value = it->second, "color";
  if (auto it = vocabulary_.materials.find(word); it != vocabulary_.materials.end()) return value = it->second, "material";
  value = word;
  if (vocabulary_.sizes.count(word)) return "size";
  if (vocabulary_.states.count(word)) return "state";
  auto cached = modifier_cache_.find(word);
  if (cached == modifier_cache_.end()) {
    std::string family = "modifier";
    if (lexicon_->IsA(word, "material")) family = "material";
    else if (lexicon_->IsA(word, "chromatic_color") && !lexicon_->IsA(word, "substance")) family = "color";
    cached = modifier_cache_.emplace(word, family).first;
  }
  return cached->second;
}

const std::vector<int>& FeatureSpace::SenseDomains(const std::string& name) {
  return lexicon_->Lookup(WithoutInstanceNumber(Normalized(name))).sense_domains;
}

const ObjectFeatures& FeatureSpace::Of(const std::string& name, const std::map<std::string, std::string>& tags, SenseMask senses) {
  std::string key = Normalized(name);
  for (const auto& [k, v] : tags) key += "\x1f" + Lower(k) + "=" + Normalized(v);
  const std::string identity_key = key;
  if (senses != kAllSenses) key += "\x1e" + std::to_string(senses);
  if (auto it = cache_.find(key); it != cache_.end()) return *it->second;

  std::map<Feature, double> features;  // feature -> weight (the largest it gets)
  auto add = [&](Feature f, double w) { KeepLargest(features, f, w); };
  add(Pack(identity(), Value(identity_key)), 1.0);
  std::set<std::string> tag_families;
  for (const auto& [k, v] : tags) {
    const std::string family = Lower(k), value = Normalized(v);
    if (value.empty()) continue;
    add(Pack(Family(family), Value(value)), 1.0);
    tag_families.insert(family);
  }
  // semantic and gloss evidence from the head noun
  // (read from the normalized name, the cache key's: "cup_2" and "cup 2" are one cup)
  const std::string lexical_name = WithoutInstanceNumber(Normalized(name));
  const LexicalEntry& entry = lexicon_->Lookup(lexical_name);
  const uint32_t semantic = Family("semantic"), gloss = Family("gloss");
  // a shared synset says as much as it is specific (like Wu-Palmer): "writing implement" more
  // than "artifact", and far more than "abstraction" from some rare sense
  // (only the senses kept: `senses` bit i for sense i, senses past 63 with the last bit)
  std::set<uint32_t> synsets;
  std::set<std::string> gloss_words, parent_gloss_words;
  for (size_t i = 0; i < entry.senses.size(); ++i) {
    if (!(senses >> std::min<size_t>(i, 63) & 1)) continue;
    const LexicalSense& s = entry.senses[i];
    synsets.insert(s.closure.begin(), s.closure.end());
    gloss_words.insert(s.gloss_words.begin(), s.gloss_words.end());
    parent_gloss_words.insert(s.parent_gloss_words.begin(), s.parent_gloss_words.end());
  }
  for (const auto& w : gloss_words) parent_gloss_words.erase(w);
  size_t deepest = 1;
  for (uint32_t s : synsets) deepest = std::max(deepest, lexicon_->Depth(s));
  for (uint32_t s : synsets) add(Pack(semantic, s | kSynsetBit), double(lexicon_->Depth(s)) / double(deepest));
  for (const auto& w : gloss_words) add(Pack(gloss, Value(w)), 1.0);
  // and the words defining what it is a kind of: a "pencil" is an "implement", an "implement" a
  // tool for work
  for (const auto& w : parent_gloss_words) add(Pack(gloss, Value(w)), 1.0);
  if (entry.lemma.empty() && !entry.words.empty()) {
    // a head noun WordNet lacks still matches itself
    add(Pack(semantic, Value(entry.words.back())), 1.0);
  }
  AddNameWords(entry, tag_families, features);
  auto object = std::make_unique<ObjectFeatures>();
  for (const auto& [f, w] : features) {
    object->features.push_back(f);
    object->weights.push_back(w);
  }
  return *cache_.emplace(key, std::move(object)).first->second;
}

void FeatureSpace::AddNameWords(const LexicalEntry& entry, const std::set<std::string>& tag_families,
                                std::map<Feature, double>& features) {
  const uint32_t semantic = Family("semantic"), gloss = Family("gloss");
  auto add = [&](Feature f, double w) { KeepLargest(features, f, w); };
  // the words in front of the name: what a tag of the same family would say, unless a tag says it
  for (const auto& word : entry.modifiers) {
    std::string value;
    const std::string family = ModifierFamily(word, value);
    if (family == "modifier") {
      add(Pack(gloss, Value(BaseForm(word))), 1.0);  // "coffee" in "coffee grinder" is a topic
      // and a weaker kind: a "keyboard brush" goes with the keyboard
      const LexicalEntry& m = lexicon_->Lookup(word);
      size_t m_deepest = 1;
      for (uint32_t s : m.synsets) m_deepest = std::max(m_deepest, lexicon_->Depth(s));
      for (uint32_t s : m.synsets) add(Pack(semantic, s | kSynsetBit), kModifierKindWeight * double(lexicon_->Depth(s)) / double(m_deepest));
    }
    if (tag_families.count(family)) continue;
    add(Pack(Family(family), Value(value)), 1.0);
  }
  // the head noun is a topic word too: a "percolator" is defined in terms of coffee
  if (!entry.lemma.empty()) {
    for (size_t b = 0, e; b <= entry.lemma.size(); b = e + 1) {
      e = entry.lemma.find('_', b);
      if (e == std::string::npos) e = entry.lemma.size();
      if (e > b) add(Pack(gloss, Value(entry.lemma.substr(b, e - b))), 1.0);
    }
  } else if (!entry.words.empty()) {
    add(Pack(gloss, Value(BaseForm(entry.words.back()))), 1.0);
  }
}

std::string FeatureSpace::Describe(Feature f) {
  const std::string& family = family_names_[FamilyOf(f)];
  const uint32_t value = uint32_t(f);
  if (value & kSynsetBit) {
    const std::string synset = lexicon_->SynsetName(value & ~kSynsetBit);
    return family == "semantic" ? "both are kinds of " + synset : "both have to do with " + synset;
  }
  if (family == "semantic") return "both are called " + value_names_[value];
  if (family == "gloss") return "both are defined in terms of '" + value_names_[value] + "'";
  if (family == "identity") return "it is the same object";
  if (family == "modifier") return "both are '" + value_names_[value] + "'";
  return "both have " + family + " " + value_names_[value];
}

}  // namespace hitf::reasoning::internal
