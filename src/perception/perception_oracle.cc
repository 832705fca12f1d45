// The oracle perception: ground truth, but only what the desk camera sees. Labels come from the
// segmentation frame, positions from deprojecting each object's depth pixels, the class word
// and the colour, shape and material from the object library. Occluded objects (too few pixels) are not detected.
#include <algorithm>
#include <chrono>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "perception/perception.h"

namespace hitf::perception {
namespace {

constexpr int kMinPixels = 25;   // fewer visible pixels: not detected
constexpr int kPixelStride = 2;  // deproject every second pixel in each direction

class OraclePerception : public Perception {
 public:
  std::string_view name() const override { return "oracle"; }

  Observation Observe(const sim::World& world, sim::Renderer& renderer) override {
    const auto start = std::chrono::steady_clock::now();
    Observation obs;
    obs.sim_time_s = world.time_s();
    const sim::Frame frame = renderer.Render(world, "desk_rgbd", {false, true, true});
    if (frame.labels.empty()) throw std::runtime_error("oracle perception needs a GL renderer (segmentation frames); got none");
    const auto& labels = world.SegmentationLabels();
    // which label indices are objects (the rest is desk, arm, user, room), looked up once per frame
    std::vector<char> is_object(labels.size(), 0);
    for (const auto& name : world.ObjectNames()) {
      const auto it = std::find(labels.begin(), labels.end(), name);
      if (it != labels.end()) is_object[size_t(it - labels.begin())] = 1;
    }
    std::map<int, std::vector<Eigen::Vector3d>> points;
    std::map<int, std::array<double, 4>> boxes;
    std::map<int, int> pixel_counts;
    for (int v = 0; v < frame.labels.rows; ++v) {
      const int* row = frame.labels.ptr<int>(v);
      const float* depth = frame.depth_m.ptr<float>(v);
      for (int u = 0; u < frame.labels.cols; ++u) {
        const int label = row[u];
        if (label <= 0 || size_t(label) >= labels.size() || !is_object[size_t(label)]) continue;
        ++pixel_counts[label];
        auto [it, inserted] = boxes.emplace(label, std::array<double, 4>{double(u), double(v), double(u), double(v)});
        if (!inserted) {
          auto& b = it->second;
          b = {std::min(b[0], double(u)), std::min(b[1], double(v)), std::max(b[2], double(u)), std::max(b[3], double(v))};
        }
        if (u % kPixelStride || v % kPixelStride || depth[u] <= 0) continue;
        const Eigen::Vector3d p_cam = sim::Deproject(frame.camera.intrinsics, u, v, depth[u]);
        points[label].push_back(frame.camera.T_world_cam * p_cam);
      }
    }
    const double desk_top = world.manifest().desk.top_z_m;
    for (const auto& [label, count] : pixel_counts) {
      if (count < kMinPixels || points[label].empty()) continue;
      const std::string& name = labels[size_t(label)];
      const sim::ObjectInfo& info = world.library().Get(name);
      // the footprint: the smallest rotated rectangle around the seen points, projected on the desk
      std::vector<cv::Point2f> xy;
      for (const auto& p : points[label]) xy.emplace_back(float(p.x()), float(p.y()));
      const cv::RotatedRect rect = cv::minAreaRect(xy);
      Detection d;
      d.label = name;
      d.class_name = info.category;
      std::replace(d.class_name.begin(), d.class_name.end(), '_', ' ');
      // what the paper's attribute head gives; category and function are not perceived
      d.tags = {{"color", info.color}, {"shape", info.shape}, {"material", info.material}};
      d.footprint.center_xy_m = {rect.center.x, rect.center.y};
      d.footprint.half_extents_m = {rect.size.width / 2.0, rect.size.height / 2.0};
      d.footprint.yaw_rad = rect.angle * M_PI / 180.0;
      d.position_world_m = {rect.center.x, rect.center.y, desk_top};
      d.bbox_px = boxes[label];
      d.pixels = count;
      obs.detections.push_back(std::move(d));
    }
    std::sort(obs.detections.begin(), obs.detections.end(), [](const Detection& a, const Detection& b) { return a.label < b.label; });
    obs.elapsed_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return obs;
  }
};

struct Backend {
  const char* name;
  std::unique_ptr<Perception> (*make)();
};
constexpr Backend kBackends[] = {
    {"oracle", [] { return std::unique_ptr<Perception>(std::make_unique<OraclePerception>()); }},
};

}  // namespace

std::vector<std::string> PerceptionBackendNames() {
  std::vector<std::string> names;
  for (const auto& b : kBackends) names.push_back(b.name);
  return names;
}

std::unique_ptr<Perception> MakePerception(std::string_view name) {
  for (const auto& b : kBackends) {
    if (name == b.name) return b.make();
  }
  throw InputError("--perception", "", "unknown perception backend '" + std::string(name) + "' (valid: " + JoinNames(PerceptionBackendNames()) + ")");
}

}  // namespace hitf::perception
