#include <cmath>
#include <fstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sim/sim.h"

namespace hitf::sim {
namespace {

void WriteImage(const std::filesystem::path& path, const cv::Mat& img) {
  if (!cv::imwrite(path.string(), img)) throw std::runtime_error("cannot write " + path.string());
}

}  // namespace

void WriteTextFile(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();  // flushes: a full disk shows up here
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

namespace {

// a stable colour per label id: background black, the fixed classes (floor, desk, arm, user,
// room) in muted greys and browns, objects at golden-ratio-spaced hues so neighbours differ
cv::Vec3b LabelColor(int id) {
  static const cv::Vec3b kFixed[] = {{0, 0, 0}, {70, 70, 70}, {150, 130, 110}, {110, 110, 140}, {170, 150, 150}, {45, 45, 60}};
  if (id >= 0 && id < 6) return kFixed[id];  // BGR
  const double hue = std::fmod((id - 6) * 0.618033988749895, 1.0) * 180.0;  // OpenCV hue range
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue, 220, 240)), bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  return bgr.at<cv::Vec3b>(0, 0);
}

}  // namespace

void WriteNpy(const cv::Mat& mat, const std::filesystem::path& path) {
  if (mat.type() != CV_32FC1 || !mat.isContinuous()) throw std::invalid_argument("WriteNpy needs a continuous CV_32FC1");
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + std::to_string(mat.rows) + ", " +
                       std::to_string(mat.cols) + "), }";
  // magic (6) + version (2) + header length (2) + header, padded with spaces to a multiple of 64
  const size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header.push_back('\n');
  std::ofstream out(path, std::ios::binary);
  const char magic[] = "\x93NUMPY\x01\x00";
  out.write(magic, 8);
  const uint16_t len = uint16_t(header.size());
  const char len_le[2] = {char(len & 0xFF), char(len >> 8)};
  out.write(len_le, 2);
  out.write(header.data(), std::streamsize(header.size()));
  out.write(reinterpret_cast<const char*>(mat.data), std::streamsize(mat.total() * sizeof(float)));
  out.close();
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

void WriteFrameFiles(const Frame& frame, const std::vector<std::string>& labels, const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
  if (!frame.rgb.empty()) {
    cv::Mat bgr;
    cv::cvtColor(frame.rgb, bgr, cv::COLOR_RGB2BGR);
    WriteImage(dir / "rgb.png", bgr);
  }
  if (!frame.depth_m.empty()) {
    cv::Mat mm;
    frame.depth_m.convertTo(mm, CV_16UC1, 1000.0);  // saturates at 65.535 m
    WriteImage(dir / "depth.png", mm);
    WriteNpy(frame.depth_m, dir / "depth.npy");
  }
  if (!frame.labels.empty()) {
    std::vector<cv::Vec3b> palette(labels.size() + 1);
    for (size_t i = 0; i < palette.size(); ++i) palette[i] = LabelColor(int(i));
    cv::Mat color(frame.labels.size(), CV_8UC3);
    for (int r = 0; r < color.rows; ++r) {
      for (int c = 0; c < color.cols; ++c) {
        const int id = frame.labels.at<int>(r, c);
        color.at<cv::Vec3b>(r, c) = palette[id >= 0 && id < int(labels.size()) ? id : labels.size()];
      }
    }
    WriteImage(dir / "seg.png", color);
    nlohmann::json seg = nlohmann::json::object();
    std::vector<int> pixels(labels.size(), 0);
    for (int r = 0; r < frame.labels.rows; ++r) {
      for (int c = 0; c < frame.labels.cols; ++c) {
        const int id = frame.labels.at<int>(r, c);
        if (id >= 0 && id < int(pixels.size())) ++pixels[id];
      }
    }
    for (size_t i = 0; i < labels.size(); ++i) seg["labels"][std::to_string(i)] = labels[i];
    for (size_t i = 0; i < labels.size(); ++i) {
      if (pixels[i]) seg["pixels"][labels[i]] = pixels[i];
    }
    seg["encoding"] = "seg.png colours are per label id; the ids themselves are in labels";
    WriteTextFile(dir / "seg.json", JsonText(seg, 2) + "\n");
  }
  const CameraIntrinsics& k = frame.camera.intrinsics;
  const Eigen::Matrix4d t = frame.camera.T_world_cam.matrix();
  nlohmann::json cam;
  cam["camera"] = frame.camera.name;
  cam["width"] = k.width;
  cam["height"] = k.height;
  cam["K"] = {{k.fx, 0.0, k.cx}, {0.0, k.fy, k.cy}, {0.0, 0.0, 1.0}};
  for (int r = 0; r < 4; ++r) cam["T_world_cam"].push_back({t(r, 0), t(r, 1), t(r, 2), t(r, 3)});
  cam["znear_m"] = k.znear_m;
  cam["zfar_m"] = k.zfar_m;
  cam["fovy_deg"] = k.fovy_deg;
  cam["sim_time_s"] = frame.sim_time_s;
  cam["conventions"] = "OpenCV camera frame (x right, y down, z forward); pixel centres at integer (u, v); "
                       "depth is metres along z, 0 = no return; T_world_cam maps camera to world coordinates";
  WriteTextFile(dir / "camera.json", JsonText(cam, 2) + "\n");
}

}  // namespace hitf::sim
