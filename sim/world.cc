#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <sstream>

#include <cstdio>
#include <cstring>

#include <mujoco/mujoco.h>
#include <opencv2/imgproc.hpp>

#include "sim/internal/mjcf_files.h"
#include "sim/internal/world_objects.h"
#include "sim/internal/world_state.h"

namespace hitf::sim {
namespace {

constexpr char kObjectsMarker[] = "<!-- hitf:objects -->";
constexpr char kAssetsMarker[] = "<!-- hitf:assets -->";
using geometry::kDeg;

std::string ReadText(const std::filesystem::path& path) {
  std::string xml = ReadFileBounded(path, internal::kMaxMjcfBytes, "an MJCF scene file");
  internal::CheckReferencedFiles(path, xml);
  return xml;
}

int RequireId(const mjModel* m, int type, const std::string& name, const SceneManifest& manifest) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) {
    throw InputError(manifest.mjcf_path.string(), name, "the scene MJCF has no element with this name");
  }
  return id;
}

// the manifest describes the MJCF: the desk top, the arm's home pose and gripper opening must agree
void CheckManifestAgainstModel(const SceneManifest& manifest, const mjModel* m, const mjData* d, const SceneIds& ids) {
  const std::string where = manifest.manifest_path.string();
  const int g = ids.desk_top_geom;
  const double* size = m->geom_size + 3 * g;
  const double top = d->geom_xpos[3 * g + 2] + size[2];
  const bool axis_aligned = std::abs(d->geom_xmat[9 * g] - 1) < 1e-6 && std::abs(d->geom_xmat[9 * g + 4] - 1) < 1e-6;
  if (m->geom_type[g] != mjGEOM_BOX || !axis_aligned || std::abs(top - manifest.desk.top_z_m) > 0.002 ||
      std::abs(2 * size[0] - manifest.desk.size_xy_m.x()) > 0.005 || std::abs(2 * size[1] - manifest.desk.size_xy_m.y()) > 0.005 ||
      std::abs(d->geom_xpos[3 * g] - manifest.desk.center_xy_m.x()) > 0.005 ||
      std::abs(d->geom_xpos[3 * g + 1] - manifest.desk.center_xy_m.y()) > 0.005) {
    std::ostringstream mjcf;
    mjcf << "does not match the MJCF's desk_top (an axis-aligned box " << 2 * size[0] << " x " << 2 * size[1]
         << " m centred at " << d->geom_xpos[3 * g] << ", " << d->geom_xpos[3 * g + 1] << " with its top at z = " << top << ")";
    throw InputError(where, "desk", mjcf.str());
  }
  for (int i = 0; i < 6; ++i) {
    const int j = ids.arm_joints[i];
    const double q = manifest.arm_home_deg[i] * kDeg;
    if (m->jnt_limited[j] && (q < m->jnt_range[2 * j] || q > m->jnt_range[2 * j + 1])) {
      throw InputError(where, "arm.home_deg[" + std::to_string(i) + "]", "outside the joint's range in the MJCF");
    }
  }
  const int f = ids.finger_left_joint;
  if (manifest.gripper_open_m < m->jnt_range[2 * f] || manifest.gripper_open_m > m->jnt_range[2 * f + 1]) {
    throw InputError(where, "arm.gripper_open_m", "outside the finger joint's range in the MJCF");
  }
}

// the MJCF: the scene file with the objects' assets and bodies spliced in at its markers; the
// objects' names, in build order, into `object_names`
std::string ComposeMjcf(const SceneManifest& manifest, const ObjectLibrary& library,
                        const std::vector<internal::PlacedObject>& placed, std::vector<std::string>* object_names) {
  std::string xml = ReadText(manifest.mjcf_path);
  const size_t at_assets = xml.find(kAssetsMarker), at_objects = xml.find(kObjectsMarker);
  if (at_assets == std::string::npos || at_objects == std::string::npos) {
    // an MJCF syntax or schema error is the more useful message when there is one
    char error[1024] = "";
    internal::ModelPtr raw(mj_loadXML(manifest.mjcf_path.string().c_str(), nullptr, error, sizeof(error)));
    if (!raw) throw InputError(manifest.mjcf_path.string(), "", std::string("MJCF error: ") + error);
    throw InputError(manifest.mjcf_path.string(), at_assets == std::string::npos ? "asset" : "worldbody",
                     std::string("missing the marker comment ") +
                         (at_assets == std::string::npos ? kAssetsMarker : kObjectsMarker));
  }
  std::string assets, bodies;
  for (size_t i = 0; i < placed.size(); ++i) {
    const auto& p = placed[i];
    object_names->push_back(p.info->name);
    assets += internal::ObjectAssetsXml(*p.info, library);
    const Eigen::Vector3d at = p.parked ? internal::ParkSpot(i) : Eigen::Vector3d(p.xy.x(), p.xy.y(), manifest.desk.top_z_m + 0.0005);
    bodies += internal::ObjectBodyXml(*p.info, library, at, p.yaw);
  }
  // splice onto the markers' own lines, so MuJoCo's line numbers still match the scene file;
  // the later marker goes first so the earlier offset stays valid
  std::replace(assets.begin(), assets.end(), '\n', ' ');
  std::replace(bodies.begin(), bodies.end(), '\n', ' ');
  if (at_objects > at_assets) {
    xml.insert(at_objects + sizeof(kObjectsMarker) - 1, bodies);
    xml.insert(at_assets + sizeof(kAssetsMarker) - 1, assets);
  } else {
    xml.insert(at_assets + sizeof(kAssetsMarker) - 1, assets);
    xml.insert(at_objects + sizeof(kObjectsMarker) - 1, bodies);
  }
  return xml;
}

// compiles the MJCF from memory (<include> files resolve relative to the scene file's folder at
// `path`), its contact buffers sized for `n_objects` objects
internal::ModelPtr CompileMjcf(const std::string& path, const std::string& xml, int n_objects) {
  internal::Vfs vfs;
  if (mj_makeEmptyFileVFS(vfs.get(), path.c_str(), int(xml.size())) != 0) {
    throw std::runtime_error("cannot allocate MuJoCo VFS file for " + path);
  }
  std::memcpy(vfs.get()->filedata[vfs.get()->nfile - 1], xml.data(), xml.size());
  char error[1024] = "";
  internal::ModelPtr model(mj_loadXML(path.c_str(), vfs.get(), error, sizeof(error)));
  if (!model) throw InputError(path, "", std::string("MJCF error: ") + error);
  // every object resting somewhere (parked ones on the floor) holds a few contacts: the buffers grow
  // with the object count, so a scene holding the whole library stays stable
  mjModel* mm = model.get();
  const int n = n_objects;
  mm->nconmax = std::max(mm->nconmax, 100 + 12 * n);
  mm->njmax = std::max(mm->njmax, 200 + 48 * n);
  return model;
}

// segmentation labels: fixed classes, then one per object; and each geom's label index
void LabelGeoms(const mjModel* m, const SceneIds& ids, const std::vector<std::string>& object_names,
                std::vector<std::string>* labels, std::vector<int>* geom_label) {
  *labels = {"background", "floor", "desk", "arm", "user", "room"};
  for (const auto& n : object_names) labels->push_back(n);
  geom_label->assign(m->ngeom, 0);
  for (int g = 0; g < m->ngeom; ++g) {
    const int body = m->geom_bodyid[g];
    const char* geom_name = mj_id2name(m, mjOBJ_GEOM, g);
    const char* body_name = mj_id2name(m, mjOBJ_BODY, body);
    const std::string bn = body_name ? body_name : "";
    int label = 5;  // room: walls, chair, anything else static
    if (geom_name && std::string(geom_name) == "floor") label = 1;
    else if (bn == "desk") label = 2;
    else if (bn.rfind("arm/", 0) == 0) label = 3;
    else if (bn.rfind("user", 0) == 0) label = 4;  // user, user_head, user_hand, user_cup
    for (size_t i = 0; i < ids.object_bodies.size(); ++i) {
      if (ids.object_bodies[i] == body) label = int(6 + i);
    }
    (*geom_label)[g] = label;
  }
}

}  // namespace

SceneIds SceneIds::FromModel(const mjModel* m, const SceneManifest& manifest,
                             const std::vector<std::string>& object_names) {
  static const char* kJoints[6] = {"arm/j1_pan",         "arm/j2_shoulder",   "arm/j3_elbow",
                                   "arm/j4_wrist_pitch", "arm/j5_wrist_roll", "arm/j6_wrist_pitch2"};
  SceneIds ids;
  for (int i = 0; i < 6; ++i) {
    ids.arm_joints[i] = RequireId(m, mjOBJ_JOINT, kJoints[i], manifest);
    ids.arm_actuators[i] = RequireId(m, mjOBJ_ACTUATOR, kJoints[i], manifest);
  }
  ids.gripper_actuator = RequireId(m, mjOBJ_ACTUATOR, "arm/gripper", manifest);
  ids.finger_left_joint = RequireId(m, mjOBJ_JOINT, "arm/finger_left", manifest);
  ids.finger_right_joint = RequireId(m, mjOBJ_JOINT, "arm/finger_right", manifest);
  ids.tcp_site = RequireId(m, mjOBJ_SITE, "arm/tcp", manifest);
  ids.marker_site = RequireId(m, mjOBJ_SITE, "arm/marker", manifest);
  ids.marker_geom = RequireId(m, mjOBJ_GEOM, "arm/marker", manifest);
  ids.arm_base_body = RequireId(m, mjOBJ_BODY, "arm/base", manifest);
  ids.suction_joint = RequireId(m, mjOBJ_JOINT, "arm/suction", manifest);
  ids.suction_actuator = RequireId(m, mjOBJ_ACTUATOR, "arm/suction", manifest);
  ids.suction_cup_geom = RequireId(m, mjOBJ_GEOM, "arm/suction_cup", manifest);
  ids.user_body = RequireId(m, mjOBJ_BODY, "user", manifest);
  ids.user_mocap = m->body_mocapid[ids.user_body];
  if (ids.user_mocap < 0) throw InputError(manifest.mjcf_path.string(), "user", "the user body must be mocap=\"true\"");
  ids.face_texture = RequireId(m, mjOBJ_TEXTURE, "user_face", manifest);
  if (m->tex_type[ids.face_texture] != mjTEXTURE_2D) {
    throw InputError(manifest.mjcf_path.string(), "user_face", "the face texture must be type=\"2d\"");
  }
  // the head, the occluders in front of the face and the materials a face recolours
  auto mocap_of = [&](const char* body_name) {
    const int body = RequireId(m, mjOBJ_BODY, body_name, manifest);
    if (m->body_mocapid[body] < 0) throw InputError(manifest.mjcf_path.string(), body_name, "must be a mocap=\"true\" body");
    return m->body_mocapid[body];
  };
  ids.head_mocap = mocap_of("user_head");
  ids.hand_mocap = mocap_of("user_hand");
  ids.cup_mocap = mocap_of("user_cup");
  const int head_body = RequireId(m, mjOBJ_BODY, "user_head", manifest);
  for (int k = 0; k < 3; ++k) ids.head_offset_m[k] = m->body_pos[3 * head_body + k] - m->body_pos[3 * ids.user_body + k];
  ids.face_geom = RequireId(m, mjOBJ_GEOM, "user_face", manifest);
  ids.skin_material = RequireId(m, mjOBJ_MATERIAL, "skin", manifest);
  ids.hair_material = RequireId(m, mjOBJ_MATERIAL, "hair", manifest);
  ids.desk_top_geom = RequireId(m, mjOBJ_GEOM, "desk_top", manifest);
  for (const auto& [name, size] : manifest.camera_sizes) {
    ids.cameras[name] = RequireId(m, mjOBJ_CAMERA, name, manifest);
    if (size[0] > m->vis.global.offwidth || size[1] > m->vis.global.offheight) {
      throw InputError(manifest.manifest_path.string(), "cameras." + name,
                       "larger than the MJCF offscreen buffer (visual/global offwidth x offheight = " +
                           std::to_string(m->vis.global.offwidth) + " x " + std::to_string(m->vis.global.offheight) + ")");
    }
  }
  for (const auto& name : object_names) {
    const int body = RequireId(m, mjOBJ_BODY, "obj/" + name, manifest);
    ids.object_bodies.push_back(body);
    ids.object_qpos.push_back(m->jnt_qposadr[m->body_jntadr[body]]);
  }
  return ids;
}

std::string MujocoVersion() { return mj_versionString(); }

void CheckMujocoVersion() {
  if (mj_version() != mjVERSION_HEADER) {
    throw std::runtime_error("MuJoCo header version " + std::to_string(mjVERSION_HEADER) +
                             " does not match the library version " + std::to_string(mj_version()));
  }
}

World::World(std::unique_ptr<State> state) : state_(std::move(state)) {
  static std::atomic<uint64_t> next_serial{1};
  state_->serial = next_serial++;
}
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;
World::~World() = default;

World World::Build(const SceneManifest& manifest, const ObjectLibrary& library, const WorldOptions& options) {
  CheckMujocoVersion();
  auto st = std::make_unique<State>();
  st->manifest = manifest;
  st->library = library;
  st->seed = options.seed;

  const bool requested = !options.objects.empty();
  const std::vector<internal::PlacedObject> placed =
      internal::LayOut(manifest.desk, library, requested ? options.objects : manifest.objects, options.seed,
                       requested ? "requested objects" : manifest.manifest_path.string());
  const std::string xml = ComposeMjcf(manifest, library, placed, &st->object_names);
  st->mjcf = xml;

  const std::string path = manifest.mjcf_path.string();
  st->model = CompileMjcf(path, xml, int(st->object_names.size()));
  const mjModel* m = st->model.get();
  st->ids = SceneIds::FromModel(m, manifest, st->object_names);
  if (const int mat = m->geom_matid[st->ids.desk_top_geom]; mat >= 0) {
    for (int k = 0; k < 4; ++k) st->desk_rgba_home[size_t(k)] = m->mat_rgba[4 * mat + k];
    for (int k = 0; k < 2; ++k) st->desk_texrepeat_home[size_t(k)] = m->mat_texrepeat[2 * mat + k];
  }
  st->data.reset(mj_makeData(m));
  if (!st->data) throw std::runtime_error("mj_makeData failed for " + path);
  LabelGeoms(m, st->ids, st->object_names, &st->labels, &st->geom_label);

  World world(std::move(st));
  world.SetLighting(options.lighting.empty() ? manifest.default_lighting : options.lighting);
  mjData* d = world.data();
  d->qpos[m->jnt_qposadr[world.state_->ids.finger_left_joint]] = manifest.gripper_open_m;
  d->qpos[m->jnt_qposadr[world.state_->ids.finger_right_joint]] = manifest.gripper_open_m;
  d->ctrl[world.state_->ids.gripper_actuator] = manifest.gripper_open_m;
  mj_forward(m, d);
  world.state_->arm = ReadArmDescription(m, d, world.state_->ids, manifest);
  world.SetArmPose(world.state_->arm.home_rad);
  world.SetUserPresent(options.user_present);
  world.SetFaceAppearance(FaceAppearance{});
  mj_forward(m, d);
  CheckManifestAgainstModel(manifest, m, d, world.state_->ids);
  if (!world.Step(int(std::lround(options.settle_s / m->opt.timestep)))) {
    throw std::runtime_error("MuJoCo reported a warning while the scene settled (unstable or overfull contacts) in " +
                             manifest.mjcf_path.string());
  }
  return world;
}

const mjModel_* World::model() const { return state_->model.get(); }
mjData_* World::data() { return state_->data.get(); }
const mjData_* World::data() const { return state_->data.get(); }
const SceneManifest& World::manifest() const { return state_->manifest; }
const ObjectLibrary& World::library() const { return state_->library; }
const std::string& World::mjcf() const { return state_->mjcf; }
uint64_t World::seed() const { return state_->seed; }
double World::time_s() const { return state_->data->time; }
uint64_t World::serial() const { return state_->serial; }
double World::timestep_s() const { return state_->model->opt.timestep; }
const std::vector<std::string>& World::SegmentationLabels() const { return state_->labels; }
std::vector<std::string> World::ObjectNames() const { return state_->object_names; }

int World::LabelOfGeom(int geom_id) const {
  if (geom_id < 0 || geom_id >= int(state_->geom_label.size())) return 0;
  return state_->geom_label[geom_id];
}

uint64_t World::revision() const { return state_->revision; }

bool World::Step(int steps) {
  const bool rest_before = AtRest();
  mjData* d = state_->data.get();
  int warnings_before = 0;
  for (int w = 0; w < mjNWARNING; ++w) warnings_before += d->warning[w].number;
  for (int i = 0; i < steps; ++i) StepOnce();
  int warnings_after = 0;
  for (int w = 0; w < mjNWARNING; ++w) warnings_after += d->warning[w].number;
  if (!rest_before || !AtRest()) ++state_->revision;
  return warnings_after == warnings_before;
}

bool World::AtRest(double rest_speed, double rest_accel) const {
  const mjModel* m = state_->model.get();
  const mjData* d = state_->data.get();
  for (int k = 0; k < m->nv; ++k) {
    if (std::abs(d->qvel[k]) >= rest_speed || std::abs(d->qacc[k]) >= rest_accel) return false;
  }
  return true;
}

bool World::StepUnlessAtRest(int steps, double rest_speed, double rest_accel) {
  const mjModel* m = state_->model.get();
  mjData* d = state_->data.get();
  const bool rest_before = AtRest();
  int warnings_before = 0;
  for (int w = 0; w < mjNWARNING; ++w) warnings_before += d->warning[w].number;
  for (int i = 0; i < steps; ++i) {
    StepOnce();
    bool at_rest = true;
    for (int k = 0; k < m->nv && at_rest; ++k) at_rest = std::abs(d->qvel[k]) < rest_speed && std::abs(d->qacc[k]) < rest_accel;
    if (at_rest) {
      d->time += (steps - i - 1) * m->opt.timestep;
      break;
    }
  }
  int warnings_after = 0;
  for (int w = 0; w < mjNWARNING; ++w) warnings_after += d->warning[w].number;
  if (!rest_before || !AtRest()) ++state_->revision;
  return warnings_after == warnings_before;
}

void World::SetLighting(std::string_view preset) {
  const auto& presets = state_->manifest.lighting_presets;
  const auto it = presets.find(std::string(preset));
  if (it == presets.end()) {
    throw InputError(state_->manifest.manifest_path.string(), "lighting",
                     "unknown lighting preset '" + std::string(preset) + "' (valid: " + JoinNames(KeysOf(presets)) + ")");
  }
  state_->lighting = it->second;
  ++state_->revision;
}

const LightingPreset& World::lighting() const { return state_->lighting; }

void World::SetLighting(const LightingPreset& lighting) {
  state_->lighting = lighting;
  ++state_->revision;
}

void World::SetCameraOffset(std::string_view camera, const Eigen::Vector3d& offset_m, const Eigen::Vector3d& rotation_rad) {
  ++state_->revision;
  const auto it = state_->ids.cameras.find(std::string(camera));
  if (it == state_->ids.cameras.end()) {
    throw InputError(state_->manifest.manifest_path.string(), "camera",
                     "unknown camera '" + std::string(camera) + "' (valid: " + JoinNames(CameraNames()) + ")");
  }
  mjModel* m = state_->model.get();
  const int id = it->second;
  auto [home, inserted] = state_->camera_home.try_emplace(id);
  if (inserted) {
    for (int k = 0; k < 3; ++k) home->second[size_t(k)] = m->cam_pos[3 * id + k];
    for (int k = 0; k < 4; ++k) home->second[size_t(3 + k)] = m->cam_quat[4 * id + k];
  }
  const auto& h = home->second;
  const Eigen::Quaterniond q_home(h[3], h[4], h[5], h[6]);  // MuJoCo's camera frame (x right, y up, z back)
  // OpenCV's frame is MuJoCo's with y and z flipped
  const Eigen::Matrix3d flip = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const Eigen::Vector3d offset_mj = flip * offset_m, rot_mj = flip * rotation_rad;
  const Eigen::Vector3d pos = Eigen::Vector3d(h[0], h[1], h[2]) + q_home * offset_mj;
  Eigen::Quaterniond q = q_home;
  if (rot_mj.norm() > 0) q = q_home * Eigen::Quaterniond(Eigen::AngleAxisd(rot_mj.norm(), rot_mj.normalized()));
  q.normalize();
  for (int k = 0; k < 3; ++k) m->cam_pos[3 * id + k] = pos[k];
  m->cam_quat[4 * id] = q.w(), m->cam_quat[4 * id + 1] = q.x(), m->cam_quat[4 * id + 2] = q.y(), m->cam_quat[4 * id + 3] = q.z();
  mj_kinematics(m, state_->data.get());
  mj_camlight(m, state_->data.get());
}

void World::SetDeskLook(const Rgb& tint, double texture_repeat) {
  ++state_->revision;
  mjModel* m = state_->model.get();
  const int mat = m->geom_matid[state_->ids.desk_top_geom];
  if (mat < 0) return;
  for (int k = 0; k < 3; ++k) m->mat_rgba[4 * mat + k] = state_->desk_rgba_home[size_t(k)] * tint[size_t(k)];
  for (int k = 0; k < 2; ++k) m->mat_texrepeat[2 * mat + k] = state_->desk_texrepeat_home[size_t(k)] * float(texture_repeat);
}

void World::SetUserPresent(bool present) {
  ++state_->revision;
  const Eigen::Vector3d& p = present ? state_->manifest.user_seat_xyz_m : state_->manifest.user_away_xyz_m;
  mjData* d = state_->data.get();
  for (int k = 0; k < 3; ++k) d->mocap_pos[3 * state_->ids.user_mocap + k] = p[k];
  state_->user_present = present;
  PoseFace();
}

void World::PoseFace() {
  const SceneIds& ids = state_->ids;
  const FaceConditions& c = state_->face_conditions;
  mjData* d = state_->data.get();
  const Eigen::Vector3d body(d->mocap_pos[3 * ids.user_mocap], d->mocap_pos[3 * ids.user_mocap + 1], d->mocap_pos[3 * ids.user_mocap + 2]);
  const Eigen::Vector3d head = body + ids.head_offset_m;
  const Eigen::Quaterniond q = Eigen::AngleAxisd(c.yaw_deg * kDeg, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(-c.pitch_deg * kDeg, Eigen::Vector3d::UnitX());
  auto place = [&](int mocap, const Eigen::Vector3d& pos, const Eigen::Quaterniond& rot) {
    for (int k = 0; k < 3; ++k) d->mocap_pos[3 * mocap + k] = pos[k];
    const double wxyz[4] = {rot.w(), rot.x(), rot.y(), rot.z()};
    for (int k = 0; k < 4; ++k) d->mocap_quat[4 * mocap + k] = wxyz[k];
  };
  place(ids.head_mocap, head, q);
  // the occluders: parked beside the user's storage spot unless raised; raised, 15 cm in front of
  // the face with their top edge from the chin (occlusion 0) to the brows (occlusion 1)
  const Eigen::Vector3d away = state_->manifest.user_away_xyz_m;
  place(ids.hand_mocap, away + Eigen::Vector3d(0, 0.3, 0), Eigen::Quaterniond::Identity());
  place(ids.cup_mocap, away + Eigen::Vector3d(0, 0.6, 0), Eigen::Quaterniond::Identity());
  if (state_->user_present && c.occluder != FaceOccluder::kNone) {
    const double top_z = head.z() - 0.10 + 0.17 * std::clamp(c.occlusion, 0.0, 1.0);
    const Eigen::Vector3d front = head + Eigen::Vector3d(c.occluder_dx_m, -0.23, 0);
    if (c.occluder == FaceOccluder::kHand) {
      place(ids.hand_mocap, Eigen::Vector3d(front.x(), front.y(), top_z - 0.04),
            Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY())));
    } else {
      place(ids.cup_mocap, Eigen::Vector3d(front.x(), front.y(), top_z - 0.055), Eigen::Quaterniond::Identity());
    }
  }
  mj_kinematics(state_->model.get(), d);
  mj_camlight(state_->model.get(), d);
}

void World::SetFaceConditions(const FaceConditions& conditions) {
  const FaceConditions before = state_->face_conditions;
  state_->face_conditions = conditions;
  const bool repaint = before.smile != conditions.smile || before.mouth_open != conditions.mouth_open ||
                       before.eyes_closed != conditions.eyes_closed || before.glasses_off != conditions.glasses_off;
  if (repaint) PaintFaceTexture();
  PoseFace();
}

const FaceConditions& World::face_conditions() const { return state_->face_conditions; }

const FaceAppearance& World::face_appearance() const { return state_->face; }

std::optional<std::array<double, 4>> World::FaceBoxPx(std::string_view camera) const {
  const CameraModel cam = Camera(camera);
  if (!state_->user_present) return std::nullopt;
  const mjModel* m = state_->model.get();
  const mjData* d = state_->data.get();
  const int g = state_->ids.face_geom;
  Eigen::Matrix3d r;
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) r(a, b) = d->geom_xmat[9 * g + 3 * a + b];
  }
  const Eigen::Vector3d centre(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
  const double ax = m->geom_size[3 * g], ay = m->geom_size[3 * g + 1], az = m->geom_size[3 * g + 2];
  // the outline: the ellipsoid's rim and its front, seen from the camera
  const Eigen::Isometry3d cam_from_world = cam.T_world_cam.inverse();
  double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
  for (int k = 0; k < 48; ++k) {
    const double t = 2 * M_PI * k / 48;
    for (double zf : {0.0, 0.7}) {
      const double rim = std::sqrt(1 - zf * zf);
      const Eigen::Vector3d local(ax * rim * std::cos(t), ay * rim * std::sin(t), az * zf);
      const Eigen::Vector3d p = cam_from_world * (centre + r * local);
      if (p.z() <= 0.01) return std::nullopt;
      const Eigen::Vector2d uv = Project(cam.intrinsics, p);
      u0 = std::min(u0, uv.x()), u1 = std::max(u1, uv.x()), v0 = std::min(v0, uv.y()), v1 = std::max(v1, uv.y());
    }
  }
  const double w = cam.intrinsics.width, h = cam.intrinsics.height;
  u0 = std::clamp(u0, 0.0, w), u1 = std::clamp(u1, 0.0, w), v0 = std::clamp(v0, 0.0, h), v1 = std::clamp(v1, 0.0, h);
  if (u1 - u0 < 1 || v1 - v0 < 1) return std::nullopt;
  return std::array<double, 4>{u0, v0, u1, v1};
}

bool World::user_present() const { return state_->user_present; }

void World::SetFaceAppearance(const FaceAppearance& face) {
  ++state_->revision;
  state_->face = face;
  state_->face_conditions = {};
  mjModel* m = state_->model.get();
  // the head's skin and hair take the face's colours
  for (int k = 0; k < 3; ++k) {
    m->mat_rgba[4 * state_->ids.skin_material + k] = face.skin[size_t(k)];
    m->mat_rgba[4 * state_->ids.hair_material + k] = face.hair_color[size_t(k)];
  }
  PaintFaceTexture();
  PoseFace();
}

void World::PaintFaceTexture() {
  mjModel* m = state_->model.get();
  const int t = state_->ids.face_texture;
  const int w = m->tex_width[t], h = m->tex_height[t];
  cv::Mat img = PaintFace(state_->face, std::min(w, h), state_->face_conditions);
  if (img.cols != w || img.rows != h) cv::resize(img, img, cv::Size(w, h));
  // texture row 0 is the top of the face (the geom's local +y is up)
  std::memcpy(m->tex_rgb + m->tex_adr[t], img.data, size_t(w) * h * 3);
  ++state_->face_revision;
}

uint64_t World::face_texture_revision() const { return state_->face_revision; }

std::vector<std::string> World::CameraNames() const {
  std::vector<std::string> out;
  for (const auto& [n, unused] : state_->ids.cameras) out.push_back(n);
  return out;
}

CameraModel World::Camera(std::string_view name) const {
  const auto it = state_->ids.cameras.find(std::string(name));
  if (it == state_->ids.cameras.end()) {
    throw InputError(state_->manifest.manifest_path.string(), "camera",
                     "unknown camera '" + std::string(name) + "' (valid: " + JoinNames(CameraNames()) + ")");
  }
  const mjModel* m = state_->model.get();
  const mjData* d = state_->data.get();
  const int id = it->second;
  const auto size = state_->manifest.camera_sizes.at(it->first);
  CameraModel cam;
  cam.name = it->first;
  CameraIntrinsics& k = cam.intrinsics;
  k.width = size[0];
  k.height = size[1];
  k.fovy_deg = m->cam_fovy[id];
  k.fy = 0.5 * k.height / std::tan(0.5 * k.fovy_deg * kDeg);
  k.fx = k.fy;
  k.cx = 0.5 * (k.width - 1);
  k.cy = 0.5 * (k.height - 1);
  k.znear_m = m->vis.map.znear * m->stat.extent;
  k.zfar_m = m->vis.map.zfar * m->stat.extent;
  Eigen::Matrix3d r_mj;
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) r_mj(a, b) = d->cam_xmat[9 * id + 3 * a + b];
  }
  // MuJoCo cameras look along -z with y up; OpenCV cameras look along +z with y down
  cam.T_world_cam.linear() = r_mj * Eigen::Vector3d(1, -1, -1).asDiagonal();
  cam.T_world_cam.translation() = Eigen::Vector3d(d->cam_xpos[3 * id], d->cam_xpos[3 * id + 1], d->cam_xpos[3 * id + 2]);
  return cam;
}

}  // namespace hitf::sim

namespace hitf::sim {

void InstallMujocoMessageHandlers() {
  mju_user_warning = [](const char* msg) { std::fprintf(stderr, "hitf: MuJoCo warning: %s\n", OneLine(msg).c_str()); };
  // no exception may cross MuJoCo's C frames: the process ends here (a results folder being
  // staged is left behind and removed by the next run of the same --out)
  mju_user_error = [](const char* msg) {
    std::fprintf(stderr, "hitf: MuJoCo error: %s\n", OneLine(msg).c_str());
    std::exit(3);
  };
}

}  // namespace hitf::sim
