#include <fstream>
#include <sstream>

#include "reasoning/internal/backends.h"
#include "common/enum_table.h"

namespace hitf::reasoning {
namespace {

// the paper's placeholders (Appendix B); a template may also spell the new object's as
// {new_object_name} / {new_object_tags}, the form of templates written for earlier versions
constexpr const char* kHistory = "{history_summary}";
constexpr const char* kObjects = "{current_objects_summary}";
constexpr const char* kName[] = {"{new_object['name']}", "{new_object_name}"};
constexpr const char* kTags[] = {"{new_object['tags']}", "{new_object_tags}"};

// one pass over the template: each placeholder is replaced once and values are never rescanned,
// so an object name that looks like a placeholder stays as it is
std::string Substitute(const std::string& text, const std::map<std::string, std::string>& values) {
  std::string out;
  for (size_t i = 0; i < text.size();) {
    bool replaced = false;
    if (text[i] == '{') {
      for (const auto& [key, value] : values) {
        if (text.compare(i, key.size(), key) == 0) {
          out += value;
          i += key.size();
          replaced = true;
          break;
        }
      }
    }
    if (!replaced) out.push_back(text[i++]);
  }
  return out;
}

}  // namespace

std::string internal::TagsText(const std::map<std::string, std::string>& tags) {
  if (tags.empty()) return "(none)";
  std::string out;
  for (const auto& [k, v] : tags) out += (out.empty() ? "" : ", ") + k + "=" + v;
  return out;
}

constexpr auto kAblationConfigNames =
    MakeEnumTable<AblationConfig>({{AblationConfig::kS1, "S1"}, {AblationConfig::kS2, "S2"}, {AblationConfig::kS3, "S3"}});

AblationConfig ParseAblationConfig(std::string_view name) {
  std::string upper(name);
  for (char& c : upper) c = char(std::toupper(static_cast<unsigned char>(c)));
  if (const auto config = kAblationConfigNames.Find(upper)) return *config;
  throw InputError("--config", "", "unknown ablation config '" + std::string(name) + "' (valid: " + kAblationConfigNames.ValidNames() + ")");
}

std::string_view AblationConfigName(AblationConfig config) { return kAblationConfigNames.Name(config); }

PromptTemplate PromptTemplate::Load(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "", "cannot open prompt template");
  std::stringstream buffer;
  buffer << in.rdbuf();
  PromptTemplate t;
  t.text_ = buffer.str();
  auto has = [&](const char* p) { return t.text_.find(p) != std::string::npos; };
  for (const char* p : {kHistory, kObjects}) {
    if (!has(p)) throw InputError(path.string(), p, "placeholder missing from the template");
  }
  if (!has(kName[0]) && !has(kName[1])) throw InputError(path.string(), kName[0], "placeholder missing from the template");
  if (!has(kTags[0]) && !has(kTags[1])) throw InputError(path.string(), kTags[0], "placeholder missing from the template");
  return t;
}

PromptTemplate PromptTemplate::LoadDefault() { return Load(DataRoot() / "assets" / "prompts" / "placement.txt"); }

PromptTemplate PromptTemplate::LoadStrict() { return Load(DataRoot() / "assets" / "prompts" / "placement_strict.txt"); }

std::string PromptTemplate::Build(AblationConfig config, const std::string& history_summary,
                                  const std::vector<ObjectView>& current_objects, const ObjectView& new_object) const {
  const bool tags = config != AblationConfig::kS1;
  std::string objects;
  for (const auto& o : current_objects) {
    objects += "- " + o.name;
    if (!o.location.empty()) objects += " at " + o.location;
    if (tags) objects += " (tags: " + internal::TagsText(o.tags) + ")";
    objects += "\n";
  }
  if (objects.empty()) objects = "(the desk is empty)\n";
  objects.pop_back();
  std::string history = config == AblationConfig::kS3 && !history_summary.empty() ? history_summary : "(no history available)";
  while (!history.empty() && history.back() == '\n') history.pop_back();
  const std::string tag_text = tags ? internal::TagsText(new_object.tags) : "(not available)";
  return Substitute(text_, {{kHistory, history},
                            {kObjects, objects},
                            {kName[0], new_object.name},
                            {kName[1], new_object.name},
                            {kTags[0], tag_text},
                            {kTags[1], tag_text}});
}

}  // namespace hitf::reasoning
