// The files an MJCF names, checked before MuJoCo reads them.
#include "sim/internal/mjcf_files.h"

#include <cctype>

#include "common/common.h"

namespace hitf::sim::internal {

// the values of every `attribute`="..." (or '...') in an MJCF text
std::vector<std::string> AttributeValues(std::string_view xml, std::string_view attribute) {
  std::vector<std::string> values;
  for (size_t at = xml.find(attribute); at != std::string_view::npos; at = xml.find(attribute, at + 1)) {
    if (at > 0 && (std::isalnum(static_cast<unsigned char>(xml[at - 1])) || xml[at - 1] == '_')) continue;  // "meshfile"
    size_t k = at + attribute.size();
    while (k < xml.size() && std::isspace(static_cast<unsigned char>(xml[k]))) ++k;
    if (k >= xml.size() || xml[k] != '=') continue;
    ++k;
    while (k < xml.size() && std::isspace(static_cast<unsigned char>(xml[k]))) ++k;
    if (k >= xml.size() || (xml[k] != '"' && xml[k] != '\'')) continue;
    const size_t end = xml.find(xml[k], k + 1);
    if (end == std::string_view::npos) break;
    values.emplace_back(xml.substr(k + 1, end - k - 1));
  }
  return values;
}

// MuJoCo reads an MJCF's <include> and asset files itself, with no size limit. Every file it may
// read (the name as written, under the MJCF's folder and under each folder a compiler attribute
// names) is checked first, so a scene that names /dev/zero or a huge file is refused before MuJoCo
// allocates for it; included MJCF is scanned the same way, 8 levels deep at most.
void CheckReferencedFiles(const std::filesystem::path& mjcf, std::string_view xml, int depth) {
  if (depth > 8) throw InputError(mjcf.string(), "include", "includes nested more than 8 deep");
  const std::filesystem::path folder = mjcf.parent_path();
  std::vector<std::filesystem::path> roots = {folder};
  for (const char* dir : {"meshdir", "texturedir", "assetdir"}) {
    for (const std::string& d : AttributeValues(xml, dir)) roots.push_back(folder / d);  // an absolute d replaces folder
  }
  for (const std::string& name : AttributeValues(xml, "file")) {
    for (const auto& root : roots) {
      const std::filesystem::path candidate = root / name;
      std::error_code ec;
      if (name.empty() || !std::filesystem::exists(candidate, ec)) continue;  // MuJoCo gives its own error
      RequireBoundedFile(candidate, kMaxMjcfBytes, "a file an MJCF names (" + mjcf.string() + ")");
      const std::string ext = candidate.extension().string();
      if (ext == ".xml" || ext == ".mjcf") CheckReferencedFiles(candidate, ReadFileBounded(candidate, kMaxMjcfBytes, "an included MJCF"), depth + 1);
    }
  }
}

}  // namespace hitf::sim::internal
