#include "dnn/dnn.h"

#include <array>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>

#include "common/common.h"

namespace hitf::dnn {

namespace fs = std::filesystem;

void RequireModelFile(const fs::path& path, const std::string& option, const std::string& what) {
  if (path.empty()) throw InputError(option, "", "needs " + what);
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path.string(), option, "no such file (" + what + ")");
  if (fs::is_directory(path, ec)) throw InputError(path.string(), option, "is a folder, not " + what);
  if (fs::file_size(path, ec) == 0 && !ec) throw InputError(path.string(), option, "is empty, not " + what);
}

std::string CvReason(const cv::Exception& e) {
  std::string text = OneLine(e.err.empty() ? e.what() : e.err);
  const auto first = text.find_first_not_of(" >");
  text = first == std::string::npos ? std::string() : text.substr(first, text.find_last_not_of(" >") - first + 1);
  if (e.code == cv::Error::StsAssert) return "OpenCV's check '" + text + "' failed";
  return text;
}

cv::dnn::Net LoadOnnx(const fs::path& path, const std::string& option) {
  cv::dnn::Net net;
  try {
    net = cv::dnn::readNetFromONNX(path.string());
  } catch (const cv::Exception& e) {
    throw InputError(path.string(), option, "OpenCV cannot load it as an ONNX model: " + CvReason(e));
  } catch (const std::exception& e) {  // the protobuf parser on some malformed files
    throw InputError(path.string(), option, "OpenCV cannot load it as an ONNX model: " + OneLine(e.what()));
  }
  if (net.empty()) throw InputError(path.string(), option, "OpenCV loaded no network from it");
  net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  return net;
}

std::string FileFingerprint(const fs::path& path, const std::string& option) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), option, "cannot open it");
  uint64_t h = 1469598103934665603ull;
  char buf[65536];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    for (std::streamsize i = 0; i < in.gcount(); ++i) h = (h ^ uint8_t(buf[i])) * 1099511628211ull;
  }
  if (in.bad()) throw InputError(path.string(), option, "read error");
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
  return std::string(text, 12);
}

namespace {

// SHA-256's compression of one 64-byte block into `h`
void Sha256Block(std::array<uint32_t, 8>& h, const unsigned char* block) {
  static constexpr uint32_t k[64] = {
      0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5, 0xd807aa98, 0x12835b01, 0x243185be,
      0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174, 0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa,
      0x5cb0a9dc, 0x76f988da, 0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967, 0x27b70a85,
      0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85, 0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3,
      0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070, 0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f,
      0x682e6ff3, 0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};
  auto rotr = [](uint32_t x, int n) { return (x >> n) | (x << (32 - n)); };
  uint32_t w[64];
  for (int i = 0; i < 16; ++i) w[i] = uint32_t(block[4 * i]) << 24 | uint32_t(block[4 * i + 1]) << 16 | uint32_t(block[4 * i + 2]) << 8 | block[4 * i + 3];
  for (int i = 16; i < 64; ++i) {
    const uint32_t s0 = rotr(w[i - 15], 7) ^ rotr(w[i - 15], 18) ^ (w[i - 15] >> 3);
    const uint32_t s1 = rotr(w[i - 2], 17) ^ rotr(w[i - 2], 19) ^ (w[i - 2] >> 10);
    w[i] = w[i - 16] + s0 + w[i - 7] + s1;
  }
  uint32_t a = h[0], b = h[1], c = h[2], d = h[3], e = h[4], f = h[5], g = h[6], hh = h[7];
  for (int i = 0; i < 64; ++i) {
    const uint32_t t1 = hh + (rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25)) + ((e & f) ^ (~e & g)) + k[i] + w[i];
    const uint32_t t2 = (rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22)) + ((a & b) ^ (a & c) ^ (b & c));
    hh = g, g = f, f = e, e = d + t1, d = c, c = b, b = a, a = t1 + t2;
  }
  const uint32_t add[8] = {a, b, c, d, e, f, g, hh};
  for (int i = 0; i < 8; ++i) h[size_t(i)] += add[i];
}

}  // namespace

std::string FileSha256(const fs::path& path, const std::string& option) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), option, "cannot open it");
  std::array<uint32_t, 8> h = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  std::string pending;
  uint64_t bytes = 0;
  char buf[65536];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    pending.append(buf, size_t(in.gcount()));
    bytes += uint64_t(in.gcount());
    size_t at = 0;
    for (; at + 64 <= pending.size(); at += 64) Sha256Block(h, reinterpret_cast<const unsigned char*>(pending.data() + at));
    pending.erase(0, at);
  }
  if (in.bad()) throw InputError(path.string(), option, "read error");
  // the padding: 0x80, zeros, and the length in bits (big-endian), to a multiple of 64 bytes
  pending.push_back(char(0x80));
  while (pending.size() % 64 != 56) pending.push_back('\0');
  for (int i = 7; i >= 0; --i) pending.push_back(char((bytes * 8) >> (8 * i)));
  for (size_t at = 0; at < pending.size(); at += 64) Sha256Block(h, reinterpret_cast<const unsigned char*>(pending.data() + at));
  char text[65];
  for (size_t i = 0; i < 8; ++i) std::snprintf(text + 8 * i, 9, "%08x", h[i]);
  return std::string(text, 64);
}

void RequireDigest(const fs::path& model, const std::string& expected, const std::string& manifest_field) {
  if (expected.empty()) return;
  // every episode run builds its backends afresh: a file is hashed once per process while its
  // size and modification time stay the same
  static std::mutex mutex;
  static std::map<std::string, std::string> digests;
  std::error_code ec;
  const auto size = fs::file_size(model, ec);
  const auto written = fs::last_write_time(model, ec).time_since_epoch().count();
  const std::string key = fs::absolute(model).string() + "|" + std::to_string(size) + "|" + std::to_string(written);
  std::string actual;
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (auto it = digests.find(key); it != digests.end()) actual = it->second;
  }
  if (actual.empty()) {
    actual = FileSha256(model, manifest_field);
    std::lock_guard<std::mutex> lock(mutex);
    digests[key] = actual;
  }
  if (actual != expected) {
    throw InputError(model.string(), "", "its SHA-256 is " + actual + ", not the " + expected + " that " + manifest_field +
                                             " records: a damaged file, or not the model the manifest was written for");
  }
}

void RequireFiniteOutputs(const std::vector<cv::Mat>& outputs, const fs::path& model) {
  for (const cv::Mat& out : outputs) {
    cv::Mat values = out.reshape(1, 1);
    if (values.depth() != CV_32F && values.depth() != CV_64F) continue;
    if (!cv::checkRange(values, true, nullptr, -1e30, 1e30)) {
      throw InputError(model.string(), "", "gives NaN or infinite outputs on a dry run: its weights are damaged");
    }
  }
}

}  // namespace hitf::dnn
