// The arm: joint servos with feedforward, the gripper, the suction cup, contacts, and the arm's
// kinematics on a private copy of the model's state.
#include <algorithm>
#include <cmath>

#include <mujoco/mujoco.h>

#include "sim/internal/world_state.h"

namespace hitf::sim {
namespace {

using geometry::kDeg;

Eigen::Isometry3d PoseOf(const mjtNum* pos, const mjtNum* mat) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = mat[3 * i + j];
  t.linear() = r;
  t.translation() = Eigen::Vector3d(pos[0], pos[1], pos[2]);
  return t;
}

bool IsArmBody(const mjModel* m, int body) {
  const char* name = mj_id2name(m, mjOBJ_BODY, body);
  return name && std::string_view(name).rfind("arm/", 0) == 0;
}

}  // namespace

ArmDescription ReadArmDescription(const mjModel* m, const mjData* d, const SceneIds& ids, const SceneManifest& manifest) {
  ArmDescription a;
  for (int i = 0; i < 6; ++i) {
    const int j = ids.arm_joints[size_t(i)];
    a.lower_rad[i] = m->jnt_limited[j] ? m->jnt_range[2 * j] : -M_PI;
    a.upper_rad[i] = m->jnt_limited[j] ? m->jnt_range[2 * j + 1] : M_PI;
    a.home_rad[i] = manifest.arm_home_deg[size_t(i)] * kDeg;
  }
  const int f = ids.finger_left_joint;
  a.gripper_max_gap_m = 2 * m->jnt_range[2 * f + 1];
  a.gripper_open_gap_m = 2 * manifest.gripper_open_m;
  const int g = ids.gripper_actuator;
  a.gripper_max_force_n = m->actuator_forcelimited[g] ? m->actuator_forcerange[2 * g + 1] : 100;
  a.suction_force_n = m->actuator_gainprm[mjNGAIN * ids.suction_actuator];
  const int s = ids.suction_joint;
  a.suction_travel_m = m->jnt_range[2 * s + 1];
  // the relaxed cup's lowest point past the tool point, along the tool's z
  const int cup = ids.suction_cup_geom;
  const Eigen::Isometry3d tool = PoseOf(d->site_xpos + 3 * ids.tcp_site, d->site_xmat + 9 * ids.tcp_site);
  const Eigen::Isometry3d cup_pose = PoseOf(d->geom_xpos + 3 * cup, d->geom_xmat + 9 * cup);
  const double half_height = m->geom_type[cup] == mjGEOM_BOX ? m->geom_size[3 * cup + 2] : m->geom_size[3 * cup + 1];
  const Eigen::Vector3d tip = cup_pose * Eigen::Vector3d(0, 0, half_height);
  a.suction_reach_m = (tool.inverse() * tip).z();
  a.base_world = PoseOf(d->xpos + 3 * ids.arm_base_body, d->xmat + 9 * ids.arm_base_body);
  return a;
}

const ArmDescription& World::arm() const { return state_->arm; }

ArmJoints World::ArmJointPositions() const {
  ArmJoints q;
  for (int i = 0; i < 6; ++i) q[i] = state_->data->qpos[state_->model->jnt_qposadr[state_->ids.arm_joints[size_t(i)]]];
  return q;
}

ArmJoints World::ArmJointVelocities() const {
  ArmJoints v;
  for (int i = 0; i < 6; ++i) v[i] = state_->data->qvel[state_->model->jnt_dofadr[state_->ids.arm_joints[size_t(i)]]];
  return v;
}

void World::SetArmTargets(const ArmJoints& q_rad, const ArmJoints& qd_rad_s) {
  const ArmDescription& a = state_->arm;
  state_->arm_target_q = q_rad.cwiseMax(a.lower_rad).cwiseMin(a.upper_rad);
  state_->arm_target_qd = qd_rad_s;
}

const ArmJoints& World::arm_targets() const { return state_->arm_target_q; }

void World::SetArmPose(const ArmJoints& q_rad) {
  ++state_->revision;
  const mjModel* m = state_->model.get();
  mjData* d = state_->data.get();
  SetArmTargets(q_rad);
  for (int i = 0; i < 6; ++i) {
    const int j = state_->ids.arm_joints[size_t(i)];
    d->qpos[m->jnt_qposadr[j]] = state_->arm_target_q[i];
    d->qvel[m->jnt_dofadr[j]] = 0;
  }
  mj_forward(m, d);
  ApplyArmServos();
}

void World::ApplyArmServos() {
  // position servo + feedforward of gravity/Coriolis (qfrc_bias) and joint damping: with
  // u = q_ref + (bias + damping * qd_ref) / kp the servo's force kp (u - q) cancels them at q_ref
  const mjModel* m = state_->model.get();
  mjData* d = state_->data.get();
  for (int i = 0; i < 6; ++i) {
    const int j = state_->ids.arm_joints[size_t(i)];
    const int act = state_->ids.arm_actuators[size_t(i)];
    const int dof = m->jnt_dofadr[j];
    const double kp = m->actuator_gainprm[mjNGAIN * act];
    const double ff = d->qfrc_bias[dof] + m->dof_damping[dof] * state_->arm_target_qd[i];
    double u = state_->arm_target_q[i] + ff / kp;
    if (m->actuator_ctrllimited[act]) u = std::clamp(u, m->actuator_ctrlrange[2 * act], m->actuator_ctrlrange[2 * act + 1]);
    d->ctrl[act] = u;
  }
  d->ctrl[state_->ids.suction_actuator] = state_->suction_on ? 1.0 : 0.0;
}

void World::StepOnce() {
  const mjModel* m = state_->model.get();
  mjData* d = state_->data.get();
  mj_step1(m, d);
  ApplyArmServos();
  mj_step2(m, d);
}

void World::SetGripperTarget(double gap_m, double max_force_n) {
  const mjModel* m = state_->model.get();
  mjModel* mm = state_->model.get();
  const int g = state_->ids.gripper_actuator;
  const double f = std::clamp(max_force_n, 0.0, state_->arm.gripper_max_force_n);
  mm->actuator_forcerange[2 * g] = -f;
  mm->actuator_forcerange[2 * g + 1] = f;
  state_->data->ctrl[g] = std::clamp(gap_m / 2, m->actuator_ctrlrange[2 * g], m->actuator_ctrlrange[2 * g + 1]);
}

double World::GripperGap() const {
  return 2 * state_->data->qpos[state_->model->jnt_qposadr[state_->ids.finger_left_joint]];
}

void World::SetSuction(bool on) { state_->suction_on = on; }
bool World::suction_on() const { return state_->suction_on; }

double World::SuctionCompression() const {
  return state_->data->qpos[state_->model->jnt_qposadr[state_->ids.suction_joint]];
}

bool World::SuctionSealed() const {
  const mjData* d = state_->data.get();
  const int cup = state_->ids.suction_cup_geom;
  for (int c = 0; c < d->ncon; ++c) {
    if (d->contact[c].geom1 == cup || d->contact[c].geom2 == cup) return true;
  }
  return false;
}

std::vector<ContactReport> World::Contacts(double min_force_n) const {
  const mjModel* m = state_->model.get();
  mjData* d = state_->data.get();
  std::vector<ContactReport> out;
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& con = d->contact[c];
    if (con.exclude) continue;
    mjtNum force[6];
    mj_contactForce(m, d, c, force);
    if (std::abs(force[0]) <= min_force_n) continue;
    auto name = [&](int geom) {
      return state_->labels[size_t(state_->geom_label[size_t(geom)])];
    };
    out.push_back({name(con.geom1), name(con.geom2), std::abs(force[0]), Eigen::Vector3d(con.pos[0], con.pos[1], con.pos[2])});
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// kinematics on a private mjData

struct ArmKinematics::State {
  const World::State* world = nullptr;
  internal::DataPtr data;
  std::vector<int> shape_geoms;  // the arm's colliding geoms
  void Pose(const ArmJoints& q, double gap_m) {
    const mjModel* m = world->model.get();
    mjData* d = data.get();
    for (int i = 0; i < 6; ++i) d->qpos[m->jnt_qposadr[world->ids.arm_joints[size_t(i)]]] = q[i];
    d->qpos[m->jnt_qposadr[world->ids.finger_left_joint]] = gap_m / 2;
    d->qpos[m->jnt_qposadr[world->ids.finger_right_joint]] = gap_m / 2;
    d->qpos[m->jnt_qposadr[world->ids.suction_joint]] = 0;
    mj_kinematics(m, d);
  }
};

ArmKinematics::ArmKinematics(const World& world) : state_(std::make_unique<State>()) {
  state_->world = world.state_.get();
  const mjModel* m = world.model();
  state_->data.reset(mj_makeData(m));
  if (!state_->data) throw std::runtime_error("mj_makeData failed for the arm's kinematics");
  std::copy(world.data()->qpos, world.data()->qpos + m->nq, state_->data->qpos);
  for (int g = 0; g < m->ngeom; ++g) {
    if ((m->geom_contype[g] || m->geom_conaffinity[g]) && IsArmBody(m, m->geom_bodyid[g])) {
      state_->shape_geoms.push_back(g);
    }
  }
}

ArmKinematics::~ArmKinematics() = default;
ArmKinematics::ArmKinematics(ArmKinematics&&) noexcept = default;
ArmKinematics& ArmKinematics::operator=(ArmKinematics&&) noexcept = default;

const ArmDescription& ArmKinematics::arm() const { return state_->world->arm; }

Eigen::Isometry3d ArmKinematics::ToolPose(const ArmJoints& q) const {
  state_->Pose(q, state_->world->arm.gripper_open_gap_m);
  const int s = state_->world->ids.tcp_site;
  return PoseOf(state_->data->site_xpos + 3 * s, state_->data->site_xmat + 9 * s);
}

Eigen::Matrix<double, 6, 6> ArmKinematics::ToolJacobian(const ArmJoints& q) const {
  const mjModel* m = state_->world->model.get();
  mjData* d = state_->data.get();
  state_->Pose(q, state_->world->arm.gripper_open_gap_m);
  mj_comPos(m, d);
  std::vector<mjtNum> jacp(size_t(3 * m->nv)), jacr(size_t(3 * m->nv));
  mj_jacSite(m, d, jacp.data(), jacr.data(), state_->world->ids.tcp_site);
  Eigen::Matrix<double, 6, 6> jac;
  for (int k = 0; k < 6; ++k) {
    const int dof = m->jnt_dofadr[state_->world->ids.arm_joints[size_t(k)]];
    for (int r = 0; r < 3; ++r) {
      jac(r, k) = jacp[size_t(r * m->nv + dof)];
      jac(3 + r, k) = jacr[size_t(r * m->nv + dof)];
    }
  }
  return jac;
}

Eigen::Vector3d ArmKinematics::MarkerPosition(const ArmJoints& q) const {
  state_->Pose(q, state_->world->arm.gripper_open_gap_m);
  const int s = state_->world->ids.marker_site;
  return Eigen::Vector3d(state_->data->site_xpos + 3 * s);
}

double ArmKinematics::marker_radius_m() const {
  return state_->world->model->geom_size[3 * state_->world->ids.marker_geom];
}

std::vector<CollisionShape> ArmKinematics::LinkShapes(const ArmJoints& q, double gripper_gap_m) const {
  const mjModel* m = state_->world->model.get();
  const mjData* d = state_->data.get();
  state_->Pose(q, gripper_gap_m);
  std::vector<CollisionShape> out;
  for (int g : state_->shape_geoms) {
    CollisionShape s;
    switch (m->geom_type[g]) {
      case mjGEOM_BOX: s.type = CollisionShape::Type::kBox; break;
      case mjGEOM_SPHERE: s.type = CollisionShape::Type::kSphere; break;
      case mjGEOM_CYLINDER: s.type = CollisionShape::Type::kCylinder; break;
      case mjGEOM_CAPSULE: s.type = CollisionShape::Type::kCapsule; break;
      default: continue;  // the arm has no other kinds
    }
    s.half_size_m = Eigen::Vector3d(m->geom_size + 3 * g);
    s.pose_world = PoseOf(d->geom_xpos + 3 * g, d->geom_xmat + 9 * g);
    const char* name = mj_id2name(m, mjOBJ_GEOM, g);
    s.name = name ? name : "";
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace hitf::sim
