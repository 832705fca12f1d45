// Small helpers the studies share (perception and identity): rounding for reports, JSON files and a
// streaming uint8 .npy writer.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/common.h"
#include "sim/sim.h"

namespace hitf::harness::internal {

/// `x` rounded to four decimals (report figures).
inline double Round4(double x) { return std::round(x * 1e4) / 1e4; }
/// Writes `json` to `path`, indented by one space, with a final newline.
inline void WriteJson(const std::filesystem::path& path, const nlohmann::json& json) { sim::WriteTextFile(path, JsonText(json, 1) + "\n"); }

// a uint8 NumPy array [N, C, H, W] written as rows come in; the header is rewritten with N at the end
class NpyU8Writer {
 public:
  NpyU8Writer(const std::filesystem::path& path, std::array<int, 3> row_shape) : path_(path), row_shape_(row_shape), out_(path, std::ios::binary) {
    if (!out_) throw std::runtime_error("cannot write " + path.string());
    WriteHeader();
  }
  /// Appends one row of values in [0, 1], stored as round(v * 255).
  void Append(const std::vector<float>& values) {
    std::vector<uint8_t> bytes(values.size());
    for (size_t i = 0; i < values.size(); ++i) bytes[i] = uint8_t(std::lround(std::clamp(values[i], 0.f, 1.f) * 255.f));
    out_.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    ++rows_;
  }
  /// Appends one row of bytes as they are (the row's size must match the shape).
  void AppendBytes(const uint8_t* bytes, size_t size) {
    out_.write(reinterpret_cast<const char*>(bytes), std::streamsize(size));
    ++rows_;
  }
  void Close() {
    out_.seekp(0);
    WriteHeader();
    out_.close();
    if (!out_) throw std::runtime_error("cannot write " + path_.string());
  }
  int rows() const { return rows_; }

 private:
  void WriteHeader() {
    std::string header = "{'descr': '|u1', 'fortran_order': False, 'shape': (" + std::to_string(rows_) + ", " + std::to_string(row_shape_[0]) +
                         ", " + std::to_string(row_shape_[1]) + ", " + std::to_string(row_shape_[2]) + "), }";
    header.resize(117, ' ');  // a fixed length (10 + 117 + 1 = 128), so the final count fits in place
    header.push_back('\n');
    out_.write("\x93NUMPY\x01\x00", 8);
    const char len[2] = {char(header.size() & 0xFF), char(header.size() >> 8)};
    out_.write(len, 2);
    out_.write(header.data(), std::streamsize(header.size()));
  }
  std::filesystem::path path_;
  std::array<int, 3> row_shape_;
  std::ofstream out_;
  int rows_ = 0;
};

}  // namespace hitf::harness::internal
