// The attribute vocabularies (colour, shape, material) and what each ablation config may see.
#include <algorithm>
#include <cctype>

#include "reasoning/reasoning.h"

namespace hitf::reasoning {
namespace {

std::string LowerWord(std::string_view word) {
  std::string out(word);
  for (auto& c : out) c = char(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// reads {"<list_key>": {name: ...} or [name, ...], "<synonyms_key>": {word: name}} into word -> name
void ReadVocabulary(const std::filesystem::path& path, const char* list_key, const char* synonyms_key,
                    std::map<std::string, std::string>& out) {
  const auto json = ReadJsonFile(path);
  JsonReader r(json, path.string());
  const auto list = r.Child(list_key);
  if (list.value().is_object()) {
    for (const auto& [name, _] : list.value().items()) out[LowerWord(name)] = name;
  } else if (list.value().is_array()) {
    for (size_t i = 0; i < list.value().size(); ++i) {
      if (!list.value()[i].is_string()) r.Fail(list_key, "must hold names (strings)");
      const auto name = list.value()[i].get<std::string>();
      out[LowerWord(name)] = name;
    }
  } else {
    r.Fail(list_key, "must be an object or an array of names");
  }
  if (!synonyms_key || !r.Has(synonyms_key)) return;
  const auto synonyms = r.Child(synonyms_key);
  if (!synonyms.value().is_object()) r.Fail(synonyms_key, "must be an object of word -> name");
  for (const auto& [word, name] : synonyms.value().items()) {
    if (!name.is_string()) synonyms.Fail(word, "must be a string");
    out[LowerWord(word)] = name.get<std::string>();
  }
}

AttributeVocabulary LoadShipped() {
  AttributeVocabulary v;
  const auto vocab = DataRoot() / "assets" / "vocab";
  ReadVocabulary(vocab / "colors.json", "colors", nullptr, v.colors);
  ReadVocabulary(vocab / "materials.json", "materials", nullptr, v.materials);
  ReadVocabulary(vocab / "shapes.json", "shapes", "synonyms", v.shapes);
  // colour synonyms and material adjectives live with the other modifier words
  const auto modifiers_path = vocab / "modifiers.json";
  const auto modifiers = ReadJsonFile(modifiers_path);
  JsonReader r(modifiers, modifiers_path.string());
  for (const auto& [key, target] : {std::pair<const char*, std::map<std::string, std::string>*>{"color_synonyms", &v.colors},
                                    {"material_adjectives", &v.materials}}) {
    const auto child = r.Child(key);
    if (!child.value().is_object()) r.Fail(key, "must be an object of word -> name");
    for (const auto& [word, name] : child.value().items()) {
      if (!name.is_string()) child.Fail(word, "must be a string");
      (*target)[LowerWord(word)] = name.get<std::string>();
    }
  }
  return v;
}

// the words of a name: split at spaces, '_' and '-'
std::vector<std::string> NameWords(const std::string& name) {
  std::vector<std::string> words;
  std::string cur;
  for (char c : name) {
    if (c == ' ' || c == '_' || c == '-' || c == '\t') {
      if (!cur.empty()) words.push_back(std::move(cur)), cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) words.push_back(std::move(cur));
  return words;
}

// a name with every attribute word removed ("cup_white_ceramic" -> "cup"); "object" if nothing is left
std::string WithoutAttributeWords(const std::string& name, const AttributeVocabulary& vocabulary) {
  std::string out;
  for (const auto& w : NameWords(name)) {
    if (vocabulary.Contains(w)) continue;
    if (!out.empty()) out += ' ';
    out += w;
  }
  return out.empty() ? "object" : out;
}

void KeepAttributeTags(std::map<std::string, std::string>& tags) {
  for (auto it = tags.begin(); it != tags.end();) it = IsVisibleTag(it->first) ? std::next(it) : tags.erase(it);
}

}  // namespace

bool IsVisibleTag(std::string_view key) {
  const auto& keys = AttributeVocabulary::Keys();
  return std::find(keys.begin(), keys.end(), key) != keys.end();
}

const std::vector<std::string>& AttributeVocabulary::Keys() {
  static const std::vector<std::string> kKeys = {"color", "shape", "material"};
  return kKeys;
}

const AttributeVocabulary& AttributeVocabulary::Shipped() {
  static const AttributeVocabulary kShipped = LoadShipped();
  return kShipped;
}

bool AttributeVocabulary::Contains(std::string_view word) const {
  const std::string w = LowerWord(word);
  return colors.count(w) || materials.count(w) || shapes.count(w);
}

PlacementQuery VisibleQuery(const PlacementQuery& query, AblationConfig config) {
  PlacementQuery v = query;
  if (config != AblationConfig::kS3) {
    v.history.clear();
    v.history_summary.clear();
  }
  for (auto* list : {&v.current_objects, &v.history}) {
    for (auto& o : *list) KeepAttributeTags(o.tags);
  }
  KeepAttributeTags(v.new_object.tags);
  if (config == AblationConfig::kS1) {
    const auto& vocabulary = AttributeVocabulary::Shipped();
    // names lose their attribute words; desk objects that become namesakes are told apart
    std::map<std::string, int> seen;
    for (auto& o : v.current_objects) {
      o.tags.clear();
      o.name = WithoutAttributeWords(o.name, vocabulary);
      const int n = ++seen[o.name];
      if (n > 1) o.name += " " + std::to_string(n);
    }
    v.new_object.tags.clear();
    v.new_object.name = WithoutAttributeWords(v.new_object.name, vocabulary);
  }
  return v;
}

}  // namespace hitf::reasoning
