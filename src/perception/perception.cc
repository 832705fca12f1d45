// The perception factory table (default first).
#include "perception/perception.h"

#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "common/common.h"
#include "common/factory_table.h"
#include "perception/internal/backends.h"

namespace hitf::perception {
namespace {

struct Backend {
  const char* name;
  std::unique_ptr<Perception> (*make)(const PerceptionSetup&);
  bool needs_ground_truth;  // PerceptionSetup::truth must be given
};
constexpr Backend kBackends[] = {
    {"embedded", internal::MakeEmbeddedPerception, false},
    {"onnx", internal::MakeOnnxPerception, false},
    {"oracle", internal::MakeOraclePerception, true},
};

const Backend& BackendNamed(std::string_view name) { return FindBackend(kBackends, name, "--perception", "perception"); }

}  // namespace

std::vector<std::string> PerceptionBackendNames() { return BackendNamesOf(kBackends); }

std::string DefaultPerceptionBackend() { return kBackends[0].name; }

std::unique_ptr<Perception> MakePerception(std::string_view name, const PerceptionSetup& setup) { return BackendNamed(name).make(setup); }

bool PerceptionNeedsGroundTruth(std::string_view name) { return BackendNamed(name).needs_ground_truth; }

double FootprintIoU(const geometry::Footprint& a, const geometry::Footprint& b) {
  auto rect = [](const geometry::Footprint& f) {
    return cv::RotatedRect(cv::Point2f(float(f.center_xy_m.x()), float(f.center_xy_m.y())),
                           cv::Size2f(float(2 * f.half_extents_m.x()), float(2 * f.half_extents_m.y())), float(f.yaw_rad * 180 / M_PI));
  };
  const double area_a = 4 * a.half_extents_m.prod(), area_b = 4 * b.half_extents_m.prod();
  if (!(area_a > 0) || !(area_b > 0)) return 0;
  std::vector<cv::Point2f> overlap;
  if (cv::rotatedRectangleIntersection(rect(a), rect(b), overlap) == cv::INTERSECT_NONE || overlap.size() < 3) return 0;
  std::vector<cv::Point2f> hull;
  cv::convexHull(overlap, hull);
  const double inter = cv::contourArea(hull);
  return inter / (area_a + area_b - inter);
}

}  // namespace hitf::perception
