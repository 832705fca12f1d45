// The World's private state, shared by the sim module's world, world_objects, arm and renderer sources.
#pragma once

#include <string>
#include <vector>

#include "sim/internal/mujoco_raii.h"
#include "sim/sim.h"

namespace hitf::sim {

/// Ids of every named element the project uses, looked up once when the model is built; the
/// lookup fails with InputError naming the missing element.
struct SceneIds {
  std::array<int, 6> arm_joints{}, arm_actuators{};
  int gripper_actuator = -1, finger_left_joint = -1, finger_right_joint = -1;
  int tcp_site = -1, marker_site = -1, marker_geom = -1, arm_base_body = -1;
  int suction_joint = -1, suction_actuator = -1, suction_cup_geom = -1;
  int user_body = -1, user_mocap = -1, face_texture = -1, desk_top_geom = -1;
  int head_mocap = -1, hand_mocap = -1, cup_mocap = -1, face_geom = -1;
  int skin_material = -1, hair_material = -1;
  Eigen::Vector3d head_offset_m = Eigen::Vector3d::Zero();  // the head body's origin relative to the user body's
  std::map<std::string, int> cameras;  // manifest camera name -> camera id
  std::vector<int> object_bodies;      // in build order
  std::vector<int> object_qpos;        // qpos address of each object's free joint

  static SceneIds FromModel(const mjModel* m, const SceneManifest& manifest,
                            const std::vector<std::string>& object_names);
};

/// Reads the arm's limits, home pose, gripper, suction and base frame from a built model (`d` after
/// mj_forward at the home pose's finger opening).
ArmDescription ReadArmDescription(const mjModel* m, const mjData* d, const SceneIds& ids, const SceneManifest& manifest);

struct World::State {
  SceneManifest manifest;
  ObjectLibrary library;
  uint64_t seed = 0;
  uint64_t serial = 0;  // World::serial()
  std::string mjcf;
  internal::ModelPtr model;
  internal::DataPtr data;
  SceneIds ids;
  std::vector<std::string> object_names;
  std::vector<std::string> labels;  // segmentation labels
  std::vector<int> geom_label;      // geom id -> label index
  LightingPreset lighting;
  bool user_present = true;
  uint64_t face_revision = 0;
  FaceAppearance face;         // who sits (as last painted)
  FaceConditions face_conditions;
  uint64_t revision = 0;  // see World::revision()
  std::map<int, std::array<double, 7>> camera_home;  // camera id -> the model's cam_pos, cam_quat before any offset
  std::array<float, 4> desk_rgba_home{};             // the desk top material's rgba as built
  std::array<float, 2> desk_texrepeat_home{};
  ArmDescription arm;                              // read from the model at build
  ArmJoints arm_target_q = ArmJoints::Zero();      // the joint servos' targets ...
  ArmJoints arm_target_qd = ArmJoints::Zero();     // ... and the trajectory's velocity there
  bool suction_on = false;
};

}  // namespace hitf::sim
