// Damped least-squares inverse kinematics on MuJoCo's Jacobians, with joint limits and a
// null-space pull toward a preferred posture.
#include <algorithm>
#include <cmath>
#include <random>

#include "planning/planning.h"

namespace hitf::planning {
namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

// the pose error (position; orientation as an axis-angle vector), world frame
Vec6 PoseError(const Eigen::Isometry3d& target, const Eigen::Isometry3d& now) {
  Vec6 e;
  e.head<3>() = target.translation() - now.translation();
  const Eigen::AngleAxisd aa(target.linear() * now.linear().transpose());
  e.tail<3>() = aa.angle() * aa.axis();
  return e;
}

// one run of DLS from `start`; true when it converged
bool Converge(const sim::ArmKinematics& kin, const Eigen::Isometry3d& target, const sim::ArmJoints& start,
              const sim::ArmJoints& preferred, const IkOptions& o, IkResult* result) {
  const sim::ArmDescription& arm = kin.arm();
  sim::ArmJoints q = start.cwiseMax(arm.lower_rad).cwiseMin(arm.upper_rad);
  for (int it = 0; it <= o.max_iterations; ++it) {
    const Vec6 e = PoseError(target, kin.ToolPose(q));
    const double ep = e.head<3>().norm(), er = e.tail<3>().norm();
    if (ep <= o.position_tolerance_m && er <= o.angle_tolerance_rad) {
      result->status = IkStatus::kSolved;
      result->q = q;
      result->position_error_m = ep;
      result->angle_error_rad = er;
      return true;
    }
    if (it == o.max_iterations) break;
    const Mat6 jac = kin.ToolJacobian(q);
    const Mat6 jjt = jac * jac.transpose() + o.damping * o.damping * Mat6::Identity();
    const auto solve = jjt.ldlt();
    sim::ArmJoints dq = jac.transpose() * solve.solve(e);
    const Mat6 null_space = Mat6::Identity() - jac.transpose() * solve.solve(jac);
    dq += null_space * (o.posture_gain * (preferred - q));
    const double biggest = dq.cwiseAbs().maxCoeff();
    if (biggest > o.max_step_rad) dq *= o.max_step_rad / biggest;
    q = (q + dq).cwiseMax(arm.lower_rad).cwiseMin(arm.upper_rad);
  }
  return false;
}

}  // namespace

Eigen::Isometry3d TopDownTool(const Eigen::Vector3d& point_world, double closing_yaw_rad) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d z(0, 0, -1), x(std::cos(closing_yaw_rad), std::sin(closing_yaw_rad), 0);
  t.linear().col(0) = x;
  t.linear().col(1) = z.cross(x);
  t.linear().col(2) = z;
  t.translation() = point_world;
  return t;
}

IkResult SolveIk(const sim::ArmKinematics& kinematics, const Eigen::Isometry3d& tool_world, const sim::ArmJoints& seed,
                 const sim::ArmJoints& preferred, const IkOptions& options) {
  std::vector<sim::ArmJoints> starts = {seed, preferred};
  std::mt19937_64 rng(0x1c0ffee);  // fixed: the same query always gives the same answer
  std::uniform_real_distribution<double> spread(-0.6, 0.6);
  for (int r = 0; r < options.restarts; ++r) {
    sim::ArmJoints q = preferred;
    for (int k = 1; k < 6; ++k) q[k] += spread(rng);
    starts.push_back(q);
  }
  IkResult best;
  double best_distance = 1e18;
  for (size_t i = 0; i < starts.size(); ++i) {
    IkResult r;
    if (!Converge(kinematics, tool_world, starts[i], preferred, options, &r)) continue;
    // the seed's own solution keeps a motion continuous: take it when it is found
    if (i == 0) return r;
    const double d = (r.q - preferred).squaredNorm();
    if (d < best_distance) best = r, best_distance = d;
  }
  if (!best.ok()) {
    const Vec6 e = PoseError(tool_world, kinematics.ToolPose(seed));
    best.q = seed;
    best.position_error_m = e.head<3>().norm();
    best.angle_error_rad = e.tail<3>().norm();
  }
  return best;
}

}  // namespace hitf::planning
