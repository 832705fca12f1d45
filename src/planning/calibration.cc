// Camera -> robot base calibration: the arm shows its marker to the desk camera at several poses;
// each marker centre is found in the RGB-D frame (magenta pixels, deprojected, a sphere of known
// radius fitted), paired with the marker's position from the joint encoders by forward
// kinematics, and the rigid transform is fitted by Umeyama's SVD method (Eigen::umeyama).
#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "planning/internal/motion.h"

namespace hitf::planning {

Eigen::Isometry3d FitRigidTransform(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to) {
  if (from.size() != to.size() || from.size() < 3) {
    throw std::invalid_argument("FitRigidTransform: needs at least 3 pairs of points (got " + std::to_string(from.size()) + " and " +
                                std::to_string(to.size()) + ")");
  }
  Eigen::Matrix3Xd a(3, from.size()), b(3, to.size());
  for (size_t i = 0; i < from.size(); ++i) a.col(Eigen::Index(i)) = from[i], b.col(Eigen::Index(i)) = to[i];
  Eigen::Isometry3d t;
  t.matrix() = Eigen::umeyama(a, b, /*with_scaling=*/false);
  return t;
}

std::optional<Eigen::Vector3d> ObserveMarker(const sim::Frame& frame, double marker_radius_m) {
  if (frame.rgb.empty() || frame.depth_m.empty()) return std::nullopt;
  std::vector<Eigen::Vector3d> points;
  for (int v = 0; v < frame.rgb.rows; ++v) {
    const auto* px = frame.rgb.ptr<cv::Vec3b>(v);
    const float* z = frame.depth_m.ptr<float>(v);
    for (int u = 0; u < frame.rgb.cols; ++u) {
      // the marker is self-lit magenta: saturated red and blue, no green
      if (px[u][0] > 200 && px[u][2] > 200 && px[u][1] < 60 && z[u] > 0) {
        points.push_back(geometry::Deproject(frame.camera.intrinsics, u, v, z[u]));
      }
    }
  }
  if (points.size() < 12) return std::nullopt;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= double(points.size());
  // the centre lies behind the visible cap, along the ray; then Gauss-Newton on |p - c| = r
  Eigen::Vector3d c = mean + 0.6 * marker_radius_m * mean.normalized();
  for (int it = 0; it < 20; ++it) {
    Eigen::Matrix3d jtj = Eigen::Matrix3d::Zero();
    Eigen::Vector3d jtr = Eigen::Vector3d::Zero();
    for (const auto& p : points) {
      const Eigen::Vector3d d = p - c;
      const double n = d.norm();
      if (n < 1e-9) continue;
      const Eigen::Vector3d j = -d / n;
      jtj += j * j.transpose();
      jtr += j * (n - marker_radius_m);
    }
    const Eigen::Vector3d step = jtj.ldlt().solve(-jtr);
    c += step;
    if (step.norm() < 1e-7) break;
  }
  return c;
}

nlohmann::json CalibrationResult::ToJson() const {
  auto pose = [](const Eigen::Isometry3d& t) {
    const Eigen::Quaterniond q(t.linear());
    return nlohmann::json{{"translation_m", {t.translation().x(), t.translation().y(), t.translation().z()}},
                          {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}}};
  };
  return {{"base_T_camera", pose(base_T_camera)},
          {"world_T_camera", pose(world_T_camera)},
          {"poses_tried", poses_tried},
          {"poses_used", poses_used},
          {"rms_residual_mm", 1000 * rms_residual_m},
          {"translation_error_mm", 1000 * translation_error_m},
          {"rotation_error_deg", rotation_error_deg},
          {"sim_time_s", sim_time_s},
          {"wall_s", wall_s}};
}

CalibrationResult Calibrate(sim::World& world, sim::Renderer& renderer, const CalibrationOptions& options) {
  const auto wall0 = std::chrono::steady_clock::now();
  const double sim0 = world.time_s();
  CalibrationResult result;
  const sim::ArmDescription& arm = world.arm();
  const geometry::Desk& desk = world.manifest().desk;
  sim::ArmKinematics kin(world);
  // the hand stays 25 cm or more above the desk, over anything that stands on it; the desk is the
  // only obstacle the calibration knows
  CollisionChecker checker(kin, desk);
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> ux(-0.35, 0.35), uy(-0.22, 0.22), uz(0.25, 0.45), uyaw(-M_PI, M_PI);
  std::normal_distribution<double> noise(0, options.noise_m);
  const MotionLimits limits;
  std::vector<Eigen::Vector3d> in_camera, in_base;
  const Eigen::Isometry3d base_inv = arm.base_world.inverse();
  // positions are drawn until `poses` poses show the marker
  for (int i = 0; i < options.poses * 3 && int(in_camera.size()) < options.poses; ++i) {
    const Eigen::Vector2d xy = desk.center_xy_m + Eigen::Vector2d(ux(rng), uy(rng));
    const double z = desk.top_z_m + uz(rng), yaw0 = uyaw(rng);
    // the gripper turned a quarter at a time until the camera sees the marker (the wrist can hide it)
    for (int k = 0; k < 4; ++k) {
      const IkResult ik = SolveIk(kin, TopDownTool({xy.x(), xy.y(), z}, yaw0 + k * M_PI / 2), world.ArmJointPositions(),
                                  ReadyPosture(world, xy));
      if (!ik.ok()) continue;
      const PlanResult plan = PlanJointPath(checker, world.ArmJointPositions(), ik.q, PlannerConfig{}, options.seed + uint64_t(4 * i + k));
      if (!plan.ok()) continue;
      ++result.poses_tried;
      internal::FollowPath(world, plan.path, limits, [&] { world.Step(1); });
      world.Step(std::max(1, int(std::lround(options.settle_s / world.timestep_s()))));
      const sim::Frame frame = renderer.Render(world, options.camera, {true, true, false});
      const auto seen = ObserveMarker(frame, kin.marker_radius_m());
      if (!seen) continue;
      in_camera.push_back(*seen + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
      in_base.push_back(base_inv * kin.MarkerPosition(world.ArmJointPositions()));
      break;
    }
  }
  // home again
  const PlanResult back = PlanJointPath(checker, world.ArmJointPositions(), arm.home_rad, PlannerConfig{}, options.seed);
  if (back.ok()) internal::FollowPath(world, back.path, limits, [&] { world.Step(1); });
  result.poses_used = int(in_camera.size());
  if (result.poses_used < 4) {
    throw std::runtime_error("calibration: the marker was seen in only " + std::to_string(result.poses_used) + " of " +
                             std::to_string(result.poses_tried) + " poses (need 4) in camera '" + options.camera + "'");
  }
  result.base_T_camera = FitRigidTransform(in_camera, in_base);
  result.world_T_camera = arm.base_world * result.base_T_camera;
  double sum = 0;
  for (size_t i = 0; i < in_camera.size(); ++i) sum += (result.base_T_camera * in_camera[i] - in_base[i]).squaredNorm();
  result.rms_residual_m = std::sqrt(sum / double(in_camera.size()));
  // against ground truth, for the report only
  const Eigen::Isometry3d truth = world.Camera(options.camera).T_world_cam;
  result.translation_error_m = (result.world_T_camera.translation() - truth.translation()).norm();
  result.rotation_error_deg = Eigen::AngleAxisd(result.world_T_camera.linear().transpose() * truth.linear()).angle() * 180 / M_PI;
  result.sim_time_s = world.time_s() - sim0;
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return result;
}

}  // namespace hitf::planning
