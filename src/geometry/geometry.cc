#include "geometry/geometry.h"

#include <cmath>

namespace hitf::geometry {

std::array<Eigen::Vector2d, 4> Footprint::Corners() const {
  const Eigen::Rotation2Dd r(yaw_rad);
  const Eigen::Vector2d ax = r * Eigen::Vector2d(half_extents_m.x(), 0), ay = r * Eigen::Vector2d(0, half_extents_m.y());
  return {center_xy_m + ax + ay, center_xy_m - ax + ay, center_xy_m - ax - ay, center_xy_m + ax - ay};
}

double Footprint::Reach(const Eigen::Vector2d& d) const {
  const Eigen::Rotation2Dd r(yaw_rad);
  return std::abs(d.dot(r * Eigen::Vector2d::UnitX())) * half_extents_m.x() + std::abs(d.dot(r * Eigen::Vector2d::UnitY())) * half_extents_m.y();
}

bool Footprint::Overlaps(const Footprint& other, double clearance_m) const {
  // separating axis theorem: the rectangles are apart if their projections on one of the four edge
  // normals do not meet
  const Eigen::Vector2d delta = other.center_xy_m - center_xy_m;
  for (double yaw : {yaw_rad, other.yaw_rad}) {
    for (const Eigen::Vector2d& axis : {Eigen::Vector2d(std::cos(yaw), std::sin(yaw)), Eigen::Vector2d(-std::sin(yaw), std::cos(yaw))}) {
      if (std::abs(delta.dot(axis)) > Reach(axis) + other.Reach(axis) + clearance_m) return false;
    }
  }
  return true;
}

bool Footprint::Contains(const Eigen::Vector2d& xy_m, double margin_m) const {
  const Eigen::Vector2d local = Eigen::Rotation2Dd(-yaw_rad) * (xy_m - center_xy_m);
  return std::abs(local.x()) <= half_extents_m.x() + margin_m && std::abs(local.y()) <= half_extents_m.y() + margin_m;
}

std::map<char, Eigen::Vector3d> Desk::LetterToCoord() const {
  std::map<char, Eigen::Vector3d> out;
  for (const auto& r : regions) out[r.letter] = {r.center_xy_m.x(), r.center_xy_m.y(), top_z_m};
  return out;
}

bool Desk::Contains(double x_m, double y_m, double margin_m) const {
  const Eigen::Vector2d half = 0.5 * size_xy_m;
  return std::abs(x_m - center_xy_m.x()) <= half.x() - margin_m &&
         std::abs(y_m - center_xy_m.y()) <= half.y() - margin_m;
}

bool Desk::Contains(const Footprint& footprint, double margin_m) const {
  for (const auto& c : footprint.Corners()) {
    if (!Contains(c.x(), c.y(), margin_m)) return false;
  }
  return true;
}

std::optional<char> Desk::RegionAt(double x_m, double y_m) const {
  if (!Contains(x_m, y_m)) return std::nullopt;
  for (const auto& r : regions) {
    if (x_m >= r.min_xy_m.x() && x_m <= r.max_xy_m.x() && y_m >= r.min_xy_m.y() && y_m <= r.max_xy_m.y()) {
      return r.letter;
    }
  }
  return std::nullopt;
}

const DeskRegion* Desk::Region(char letter) const {
  for (const auto& r : regions) {
    if (r.letter == letter) return &r;
  }
  return nullptr;
}

Eigen::Matrix3d CameraIntrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

Eigen::Vector3d Deproject(const CameraIntrinsics& k, double u, double v, double depth_m) {
  return {(u - k.cx) / k.fx * depth_m, (v - k.cy) / k.fy * depth_m, depth_m};
}

Eigen::Vector2d Project(const CameraIntrinsics& k, const Eigen::Vector3d& p) {
  return {k.fx * p.x() / p.z() + k.cx, k.fy * p.y() / p.z() + k.cy};
}

}  // namespace hitf::geometry
