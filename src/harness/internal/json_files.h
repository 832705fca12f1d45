// The JSON files of a file-or-folder argument (users, episodes), shared by their loaders.
#pragma once

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "common/common.h"

namespace hitf::harness::internal {

/// `file_or_dir` itself, or the *.json files in it sorted by name; InputError naming the path when
/// it does not exist or the folder holds none (`what`: "user profile", "episode script").
inline std::vector<std::filesystem::path> JsonFilesIn(const std::filesystem::path& file_or_dir, const char* what) {
  std::error_code ec;
  if (!std::filesystem::exists(file_or_dir, ec)) throw InputError(file_or_dir.string(), "", std::string("no such ") + what + " file or folder");
  if (!std::filesystem::is_directory(file_or_dir, ec)) return {file_or_dir};
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(file_or_dir)) {
    if (e.path().extension() == ".json") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw InputError(file_or_dir.string(), "", std::string("the folder holds no ") + what + " files (*.json)");
  return files;
}

}  // namespace hitf::harness::internal
