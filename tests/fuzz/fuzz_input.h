// Shared pieces of the libFuzzer targets: hostile bytes in, and only the outcomes a parser may
// give for bad input (InputError, JsonParseFailure) are let through; anything else, a crash,
// a sanitizer report or another exception, is a finding.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "common/common.h"

namespace hitf::fuzz {

/// The input as text.
inline std::string_view AsText(const uint8_t* data, size_t size) { return {reinterpret_cast<const char*>(data), size}; }

/// Writes the input to this process's scratch file (suffix `extension`) for the parsers that read
/// files, and returns its path. The file is rewritten for every input.
inline std::filesystem::path ScratchFile(std::string_view text, const std::string& extension) {
  static const std::filesystem::path folder = [] {
    auto dir = std::filesystem::temp_directory_path() / ("hitf_fuzz_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir);
    return dir;
  }();
  const auto path = folder / ("input" + extension);
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(text.data(), std::streamsize(text.size()));
  return path;
}

/// Runs `parse`; bad input must end in InputError or JsonParseFailure, nothing else.
template <typename Fn>
void Expect(Fn&& parse) {
  try {
    parse();
  } catch (const InputError&) {
  } catch (const JsonParseFailure&) {
  }
}

}  // namespace hitf::fuzz
