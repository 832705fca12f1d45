#include "dnn/dnn.h"

#include <cstdio>
#include <fstream>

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

}  // namespace hitf::dnn
