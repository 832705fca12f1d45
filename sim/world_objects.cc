// The objects of a World: their MJCF, their layout on the desk when it is built, and their
// state and poses after.
#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

#include <mujoco/mujoco.h>

#include "sim/internal/world_objects.h"
#include "sim/internal/world_state.h"

namespace hitf::sim {
namespace {

using geometry::kDeg;

std::string Fmt(double v) {
  std::ostringstream s;
  s.precision(9);
  s << v;
  return s.str();
}

double PartVolume(const ObjectPart& p) {
  const auto& s = p.size;
  if (p.geom_type == "box") return 8 * s[0] * s[1] * s[2];
  if (p.geom_type == "cylinder") return M_PI * s[0] * s[0] * 2 * s[1];
  if (p.geom_type == "capsule") return M_PI * s[0] * s[0] * 2 * s[1] + 4.0 / 3.0 * M_PI * std::pow(s[0], 3);
  if (p.geom_type == "ellipsoid") return 4.0 / 3.0 * M_PI * s[0] * s[1] * s[2];
  return 4.0 / 3.0 * M_PI * std::pow(s[0], 3);
}

std::string MaterialName(const std::string& object, const ObjectPart& p) {
  return "obj/" + object + "/" + p.color + "_" + p.material;
}

// the four xy corners of an object's contact box at a pose (world frame)
std::array<Eigen::Vector2d, 4> FootprintCorners(const ObjectInfo& info, const Eigen::Vector2d& xy, double yaw) {
  const Eigen::Rotation2Dd r(yaw);
  const Eigen::Vector2d c(info.bbox_center_m[0], info.bbox_center_m[1]);
  const Eigen::Vector2d h(info.size_m[0] / 2, info.size_m[1] / 2);
  std::array<Eigen::Vector2d, 4> out;
  const double sx[4] = {-1, 1, 1, -1}, sy[4] = {-1, -1, 1, 1};
  for (int k = 0; k < 4; ++k) out[k] = xy + r * (c + Eigen::Vector2d(sx[k] * h.x(), sy[k] * h.y()));
  return out;
}

// separating-axis test of two convex quadrilaterals, `clearance` apart at least
bool FootprintsOverlap(const std::array<Eigen::Vector2d, 4>& a, const std::array<Eigen::Vector2d, 4>& b,
                       double clearance) {
  for (const auto* poly : {&a, &b}) {
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d edge = (*poly)[(k + 1) % 4] - (*poly)[k];
      const Eigen::Vector2d axis = Eigen::Vector2d(-edge.y(), edge.x()).normalized();
      double amin = 1e9, amax = -1e9, bmin = 1e9, bmax = -1e9;
      for (const auto& p : a) amin = std::min(amin, axis.dot(p)), amax = std::max(amax, axis.dot(p));
      for (const auto& p : b) bmin = std::min(bmin, axis.dot(p)), bmax = std::max(bmax, axis.dot(p));
      if (amax + clearance <= bmin || bmax + clearance <= amin) return false;
    }
  }
  return true;
}

bool FootprintOnDesk(const std::array<Eigen::Vector2d, 4>& corners, const Desk& desk) {
  return std::all_of(corners.begin(), corners.end(), [&](const Eigen::Vector2d& p) { return desk.Contains(p.x(), p.y()); });
}

}  // namespace

namespace internal {

// materials for one object's parts (one per distinct colour/material pair)
std::string ObjectAssetsXml(const ObjectInfo& info, const ObjectLibrary& lib) {
  std::ostringstream xml;
  std::vector<std::string> seen;
  for (const auto& p : info.parts) {
    const std::string name = MaterialName(info.name, p);
    if (std::find(seen.begin(), seen.end(), name) != seen.end()) continue;
    seen.push_back(name);
    const Rgb& c = lib.colors().at(p.color);
    const MaterialLook& look = lib.materials().at(p.material);
    xml << "    <material name=\"" << name << "\" rgba=\"" << c[0] << " " << c[1] << " " << c[2] << " "
        << look.alpha << "\" specular=\"" << look.specular << "\" shininess=\"" << look.shininess
        << "\" reflectance=\"" << look.reflectance << "\"/>\n";
  }
  return xml.str();
}

// a free body for one object: its origin at the footprint centre, resting on the desk top
std::string ObjectBodyXml(const ObjectInfo& info, const ObjectLibrary& lib, const Eigen::Vector3d& pos,
                          double yaw_rad) {
  double total_volume = 0;
  for (const auto& p : info.parts) total_volume += PartVolume(p);
  std::ostringstream xml;
  xml << "    <body name=\"obj/" << info.name << "\" pos=\"" << Fmt(pos.x()) << " " << Fmt(pos.y()) << " "
      << Fmt(pos.z()) << "\" euler=\"0 0 " << Fmt(yaw_rad / kDeg) << "\">\n";
  xml << "      <freejoint name=\"obj/" << info.name << "\"/>\n";
  for (size_t i = 0; i < info.parts.size(); ++i) {
    const ObjectPart& p = info.parts[i];
    const double mass = info.mass_kg * PartVolume(p) / total_volume;
    xml << "      <geom name=\"obj/" << info.name << "/" << i << "\" type=\"" << p.geom_type << "\" size=\"";
    const size_t n = p.geom_type == "box" || p.geom_type == "ellipsoid" ? 3 : p.geom_type == "sphere" ? 1 : 2;
    for (size_t k = 0; k < n; ++k) xml << (k ? " " : "") << Fmt(p.size[k]);
    xml << "\" pos=\"" << Fmt(p.pos_m[0]) << " " << Fmt(p.pos_m[1]) << " " << Fmt(p.pos_m[2]) << "\"";
    if (p.euler_deg != std::array<double, 3>{0, 0, 0}) {
      xml << " euler=\"" << Fmt(p.euler_deg[0]) << " " << Fmt(p.euler_deg[1]) << " " << Fmt(p.euler_deg[2]) << "\"";
    }
    xml << " mass=\"" << Fmt(mass) << "\" contype=\"0\" conaffinity=\"0\" material=\"" << MaterialName(info.name, p)
        << "\"/>\n";
  }
  // the contact proxy: the object's bounding box, invisible (group 3), massless
  const double friction = lib.materials().at(info.material).friction;
  xml << "      <geom name=\"obj/" << info.name << "/collision\" type=\"box\" size=\"" << Fmt(info.size_m[0] / 2) << " "
      << Fmt(info.size_m[1] / 2) << " " << Fmt(info.size_m[2] / 2) << "\" pos=\"" << Fmt(info.bbox_center_m[0]) << " "
      << Fmt(info.bbox_center_m[1]) << " " << Fmt(info.bbox_center_m[2]) << "\" density=\"0\" group=\"3\" rgba=\"0 0 0 0\""
      << " friction=\"" << Fmt(friction) << " 0.005 0.0001\" condim=\"3\"/>\n";
  xml << "    </body>\n";
  return xml.str();
}

// where the i-th object of a world waits off the desk: a row of spots 0.5 m apart on the floor,
// 6 m behind the robot
Eigen::Vector3d ParkSpot(size_t i) { return {-3.0 + 0.5 * double(i), -6.0, 0.002}; }

// fixed poses first (checked), then collision-free samples on the desk top from the layout RNG;
// `where` names the source of `wanted` in errors
std::vector<PlacedObject> LayOut(const Desk& desk, const ObjectLibrary& lib, const std::vector<ObjectPlacement>& wanted,
                                 uint64_t seed, const std::string& where) {
  std::mt19937_64 rng(SubSeed(seed, "world.layout"));
  std::vector<PlacedObject> placed(wanted.size());
  std::vector<std::array<Eigen::Vector2d, 4>> corners(wanted.size());
  std::vector<bool> done(wanted.size(), false);
  constexpr double kClearance = 0.01;
  auto field = [](size_t i) { return "objects[" + std::to_string(i) + "]"; };
  for (size_t i = 0; i < wanted.size(); ++i) {
    const ObjectInfo* info = lib.Find(wanted[i].name);
    if (!info) {
      throw InputError(where, field(i), "unknown object '" + wanted[i].name + "' (closest: " +
                                            JoinNames(lib.ClosestNames(wanted[i].name, 3)) + "; `hitf objects` lists all)");
    }
    for (size_t j = 0; j < i; ++j) {
      if (wanted[j].name == wanted[i].name) throw InputError(where, field(i), "object '" + wanted[i].name + "' is listed twice");
    }
    placed[i].info = info;
    placed[i].yaw = wanted[i].yaw_deg ? *wanted[i].yaw_deg * kDeg : 0.0;
    if (wanted[i].parked) {
      if (wanted[i].xy_m) throw InputError(where, field(i), "a parked object has no pose on the desk");
      placed[i].parked = true;
      placed[i].yaw = 0;
      continue;
    }
    if (!wanted[i].xy_m) continue;
    placed[i].xy = *wanted[i].xy_m;
    corners[i] = FootprintCorners(*info, placed[i].xy, placed[i].yaw);
    if (!FootprintOnDesk(corners[i], desk)) {
      throw InputError(where, field(i), "'" + info->name + "' at this pose does not lie wholly on the desk top");
    }
    for (size_t j = 0; j < i; ++j) {
      if (done[j] && FootprintsOverlap(corners[i], corners[j], 0.0)) {
        throw InputError(where, field(i), "'" + info->name + "' overlaps '" + placed[j].info->name + "' at their fixed poses");
      }
    }
    done[i] = true;
  }
  const Eigen::Vector2d half = 0.5 * desk.size_xy_m;
  std::uniform_real_distribution<double> ux(-half.x(), half.x()), uy(-half.y(), half.y()), uyaw(-M_PI, M_PI);
  for (size_t i = 0; i < wanted.size(); ++i) {
    if (done[i] || placed[i].parked) continue;
    bool ok = false;
    for (int attempt = 0; attempt < 5000 && !ok; ++attempt) {
      const Eigen::Vector2d xy = desk.center_xy_m + Eigen::Vector2d(ux(rng), uy(rng));
      const double sampled_yaw = uyaw(rng);
      const double yaw = wanted[i].yaw_deg ? *wanted[i].yaw_deg * kDeg : sampled_yaw;
      const auto c = FootprintCorners(*placed[i].info, xy, yaw);
      ok = FootprintOnDesk(c, desk);
      for (size_t j = 0; j < wanted.size() && ok; ++j) {
        if (j != i && done[j]) ok = !FootprintsOverlap(c, corners[j], kClearance);
      }
      if (ok) {
        placed[i].xy = xy;
        placed[i].yaw = yaw;
        corners[i] = c;
      }
    }
    if (!ok) {
      throw InputError(where, field(i), "cannot place '" + placed[i].info->name +
                                            "' without overlapping others: the desk is too crowded");
    }
    done[i] = true;
  }
  return placed;
}

}  // namespace internal

ObjectState World::ObjectStateOf(std::string_view name) const {
  const size_t i = IndexOf(name);
  const int body = state_->ids.object_bodies[i];
  const mjData* d = state_->data.get();
  ObjectState s;
  s.name = state_->object_names[i];
  s.position_world_m = {d->xpos[3 * body], d->xpos[3 * body + 1], d->xpos[3 * body + 2]};
  s.orientation_world = Eigen::Quaterniond(d->xquat[4 * body], d->xquat[4 * body + 1], d->xquat[4 * body + 2],
                                           d->xquat[4 * body + 3]);
  const Eigen::Matrix3d r = s.orientation_world.toRotationMatrix();
  s.yaw_rad = std::atan2(r(1, 0), r(0, 0));
  s.upright = r(2, 2) >= std::cos(30 * kDeg);
  const Desk& desk = state_->manifest.desk;
  const ObjectInfo& info = *state_->library.Find(s.name);
  const double height = s.position_world_m.z() - desk.top_z_m;
  const double tallest = std::max({info.size_m[0], info.size_m[1], info.size_m[2]});
  s.on_desk = desk.Contains(s.position_world_m.x(), s.position_world_m.y()) && height > -0.02 && height < tallest + 0.02;
  // the region is where the footprint's centre lies (what a camera sees), not the body origin
  const Eigen::Vector2d centre = info.FootprintAt(s.position_world_m.head<2>(), s.yaw_rad).center_xy_m;
  if (s.on_desk) s.region = desk.RegionAt(centre.x(), centre.y());
  return s;
}

std::vector<ObjectState> World::ObjectStates() const {
  std::vector<ObjectState> out;
  for (const auto& n : state_->object_names) out.push_back(ObjectStateOf(n));
  return out;
}

std::vector<std::pair<std::string, Footprint>> World::FootprintsOnDesk(std::string_view except) const {
  std::vector<std::pair<std::string, Footprint>> out;
  for (const auto& s : ObjectStates()) {
    if (s.name == except || !s.on_desk) continue;
    out.emplace_back(s.name, state_->library.Get(s.name).FootprintAt(s.position_world_m.head<2>(), s.yaw_rad));
  }
  return out;
}

size_t World::IndexOf(std::string_view name) const {
  const auto& names = state_->object_names;
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) {
    throw InputError(state_->manifest.name, "object", "no object '" + std::string(name) + "' in this scene");
  }
  return size_t(it - names.begin());
}

void World::SetAtRest(size_t i, const Eigen::Vector3d& position_m, double yaw_rad) {
  ++state_->revision;
  const mjModel* m = state_->model.get();
  mjData* d = state_->data.get();
  mjtNum* q = d->qpos + state_->ids.object_qpos[i];
  q[0] = position_m.x();
  q[1] = position_m.y();
  q[2] = position_m.z();
  q[3] = std::cos(yaw_rad / 2);
  q[4] = 0;
  q[5] = 0;
  q[6] = std::sin(yaw_rad / 2);
  const int dof = m->jnt_dofadr[m->body_jntadr[state_->ids.object_bodies[i]]];
  for (int k = 0; k < 6; ++k) d->qvel[dof + k] = 0;
  mj_forward(m, d);
}

void World::SetObjectPose(std::string_view name, const Eigen::Vector2d& xy_m, double yaw_rad) {
  SetAtRest(IndexOf(name), {xy_m.x(), xy_m.y(), state_->manifest.desk.top_z_m + 0.0005}, yaw_rad);
}

void World::ParkObject(std::string_view name) {
  const size_t i = IndexOf(name);
  SetAtRest(i, internal::ParkSpot(i), 0);
}

}  // namespace hitf::sim
