// hitf_geometry: desk geometry shared by the simulator, perception and the pipeline, so that the
// pipeline and perception never include the simulator. The desk top and its lettered regions,
// object footprints (oriented rectangles on the desk), pinhole cameras and (de)projection.
// Frames: world z up, metres; camera frames follow OpenCV (x right, y down, z forward).
// Header-light: Eigen only. Every function is pure and thread-safe.
#pragma once

#include <array>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace hitf::geometry {

/// One degree in radians.
inline constexpr double kDeg = M_PI / 180.0;

/// An oriented rectangle on the desk top (world frame): what an object covers.
struct Footprint {
  Eigen::Vector2d center_xy_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d half_extents_m = Eigen::Vector2d::Zero();  // along the rectangle's own x and y
  double yaw_rad = 0;
  /// True if the rectangles, each grown by clearance / 2 on every side, intersect (separating axes).
  bool Overlaps(const Footprint& other, double clearance_m = 0) const;
  /// How far the rectangle reaches from its centre along the unit direction `d`.
  double Reach(const Eigen::Vector2d& d) const;
  /// The four corners.
  std::array<Eigen::Vector2d, 4> Corners() const;
  /// True if (x, y) lies inside the rectangle grown by `margin_m` on every side.
  bool Contains(const Eigen::Vector2d& xy_m, double margin_m = 0) const;
};

/// One lettered desk region (a cell of the 3 x 3 grid), world frame.
struct DeskRegion {
  char letter = '?';
  Eigen::Vector2d center_xy_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d min_xy_m = Eigen::Vector2d::Zero(), max_xy_m = Eigen::Vector2d::Zero();
};

/// The desk top and its lettered region grid (defined once, in the scene manifest).
struct Desk {
  Eigen::Vector2d center_xy_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d size_xy_m = Eigen::Vector2d(1.0, 0.7);
  double top_z_m = 0.75;
  std::vector<DeskRegion> regions;  // in letter order

  /// The paper's letter_to_coord map: region letter -> centre on the desk top (x, y, top_z).
  std::map<char, Eigen::Vector3d> LetterToCoord() const;
  /// The region containing (x, y), or std::nullopt if the point is off the desk top.
  std::optional<char> RegionAt(double x_m, double y_m) const;
  /// The region with this letter; nullptr if there is none.
  const DeskRegion* Region(char letter) const;
  bool Contains(double x_m, double y_m, double margin_m = 0) const;
  /// True if the whole footprint lies on the desk top at least `margin_m` inside its edges.
  bool Contains(const Footprint& footprint, double margin_m = 0) const;
};

/// Intrinsics of a pinhole camera (OpenCV convention: pixel centres at integer coordinates,
/// cx = (width - 1) / 2), plus the renderer's clipping planes in metres.
struct CameraIntrinsics {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double znear_m = 0, zfar_m = 0;
  double fovy_deg = 0;
  Eigen::Matrix3d K() const;
};

/// A camera's intrinsics and pose (T_world_cam maps OpenCV camera coordinates to world).
struct CameraModel {
  std::string name;
  CameraIntrinsics intrinsics;
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
};

/// Back-projects pixel (u, v) at metric depth `depth_m` (along the optical axis) into camera
/// coordinates (OpenCV frame).
Eigen::Vector3d Deproject(const CameraIntrinsics& k, double u, double v, double depth_m);
/// Projects a camera-frame point to pixel coordinates (u, v).
Eigen::Vector2d Project(const CameraIntrinsics& k, const Eigen::Vector3d& p_cam);

}  // namespace hitf::geometry
