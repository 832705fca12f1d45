// The planning scene in FCL: the arm's links (from the kinematics at each configuration), the
// desk top, the obstacles as padded boxes on the desk, and the held object attached to the tool.
#include <algorithm>
#include <memory>

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

#include "planning/planning.h"

namespace hitf::planning {
namespace {

std::shared_ptr<fcl::CollisionGeometryd> GeometryOf(const sim::CollisionShape& s) {
  const Eigen::Vector3d& h = s.half_size_m;
  switch (s.type) {
    case sim::CollisionShape::Type::kBox: return std::make_shared<fcl::Boxd>(2 * h.x(), 2 * h.y(), 2 * h.z());
    case sim::CollisionShape::Type::kSphere: return std::make_shared<fcl::Sphered>(h.x());
    case sim::CollisionShape::Type::kCylinder: return std::make_shared<fcl::Cylinderd>(h.x(), 2 * h.y());
    case sim::CollisionShape::Type::kCapsule: return std::make_shared<fcl::Capsuled>(h.x(), 2 * h.y());
  }
  return nullptr;
}

}  // namespace

namespace internal {
// one named collision object of the planning scene (a named namespace: CollisionChecker::State
// holds them, and a unity build puts this file beside others)
struct Body {
  std::string name;
  std::unique_ptr<fcl::CollisionObjectd> object;
};
}  // namespace internal
using internal::Body;

struct CollisionChecker::State {
  const sim::ArmKinematics* kinematics = nullptr;
  double padding_m = 0.005;
  double gap_m = 0.08;
  std::vector<Body> environment;  // desk first, then obstacles
  size_t fixed = 0;               // how many of `environment` are the desk and room
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> links;  // reused per check, in LinkShapes order
  std::vector<std::string> link_names;
  std::optional<HeldObject> held;
  std::unique_ptr<fcl::CollisionObjectd> held_object;
  std::vector<std::string> allowed;
  mutable uint64_t checks = 0;

  bool Allowed(const std::string& name) const { return std::find(allowed.begin(), allowed.end(), name) != allowed.end(); }

  static bool Hit(fcl::CollisionObjectd& a, fcl::CollisionObjectd& b) {
    if (!a.getAABB().overlap(b.getAABB())) return false;
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    return fcl::collide(&a, &b, request, result) > 0;
  }

  std::optional<std::string> First(const sim::ArmJoints& q) {
    ++checks;
    const sim::ArmDescription& arm = kinematics->arm();
    for (int k = 0; k < 6; ++k) {
      if (q[k] < arm.lower_rad[k] - 1e-9 || q[k] > arm.upper_rad[k] + 1e-9) return "joint " + std::to_string(k + 1) + " limit";
    }
    const auto shapes = kinematics->LinkShapes(q, gap_m);
    if (links.empty()) {
      for (const auto& s : shapes) {
        links.push_back(std::make_unique<fcl::CollisionObjectd>(GeometryOf(s)));
        link_names.push_back(s.name);
      }
    }
    for (size_t i = 0; i < shapes.size() && i < links.size(); ++i) {
      links[i]->setTransform(shapes[i].pose_world);
      links[i]->computeAABB();
      for (const Body& e : environment) {
        if (Allowed(e.name)) continue;
        if (Hit(*links[i], *e.object)) return link_names[i] + " / " + e.name;
      }
    }
    if (held && held_object) {
      held_object->setTransform(kinematics->ToolPose(q) * held->box_in_tool);
      held_object->computeAABB();
      for (const Body& e : environment) {
        if (e.name == held->name || Allowed(e.name)) continue;
        if (Hit(*held_object, *e.object)) return held->name + " (held) / " + e.name;
      }
    }
    return std::nullopt;
  }
};

CollisionChecker::CollisionChecker(const sim::ArmKinematics& kinematics, const sim::Desk& desk, double padding_m)
    : state_(std::make_unique<State>()) {
  state_->kinematics = &kinematics;
  state_->padding_m = padding_m;
  state_->gap_m = kinematics.arm().gripper_open_gap_m;
  // the desk top as a slab 4 cm thick under its surface
  auto top = std::make_unique<fcl::CollisionObjectd>(
      std::make_shared<fcl::Boxd>(desk.size_xy_m.x(), desk.size_xy_m.y(), 0.04),
      fcl::Transform3d(Eigen::Translation3d(desk.center_xy_m.x(), desk.center_xy_m.y(), desk.top_z_m - 0.02)));
  top->computeAABB();
  state_->environment.push_back({"desk", std::move(top)});
  state_->fixed = state_->environment.size();
}

CollisionChecker::~CollisionChecker() = default;
CollisionChecker::CollisionChecker(CollisionChecker&&) noexcept = default;
CollisionChecker& CollisionChecker::operator=(CollisionChecker&&) noexcept = default;

void CollisionChecker::SetObstacles(const std::vector<SeenObject>& obstacles) {
  auto& env = state_->environment;
  env.resize(state_->fixed);
  const double pad = state_->padding_m;
  for (const SeenObject& o : obstacles) {
    const auto& f = o.footprint;
    const double h = std::max(o.height_m, 0.002);
    fcl::Transform3d tf = fcl::Transform3d::Identity();
    tf.linear() = Eigen::AngleAxisd(f.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    // the box stands on the desk: its bottom at the surface (the slab below is the desk's)
    const double desk_top = env.front().object->getTranslation().z() + 0.02;
    tf.translation() = Eigen::Vector3d(f.center_xy_m.x(), f.center_xy_m.y(), desk_top + (h + pad) / 2);
    auto obj = std::make_unique<fcl::CollisionObjectd>(
        std::make_shared<fcl::Boxd>(2 * f.half_extents_m.x() + 2 * pad, 2 * f.half_extents_m.y() + 2 * pad, h + pad), tf);
    obj->computeAABB();
    env.push_back({o.name, std::move(obj)});
  }
}

void CollisionChecker::SetHeld(std::optional<HeldObject> held) {
  state_->held = std::move(held);
  state_->held_object.reset();
  if (state_->held) {
    const Eigen::Vector3d& h = state_->held->half_extents_m;
    state_->held_object = std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Boxd>(2 * h.x(), 2 * h.y(), 2 * h.z()));
  }
}

void CollisionChecker::SetGripperGap(double gap_m) { state_->gap_m = gap_m; }
void CollisionChecker::SetAllowed(std::vector<std::string> names) { state_->allowed = std::move(names); }
bool CollisionChecker::Valid(const sim::ArmJoints& q) const { return !state_->First(q); }
std::optional<std::string> CollisionChecker::FirstCollision(const sim::ArmJoints& q) const { return state_->First(q); }
const sim::ArmKinematics& CollisionChecker::kinematics() const { return *state_->kinematics; }
uint64_t CollisionChecker::checks() const { return state_->checks; }

bool CollisionChecker::SegmentValid(const sim::ArmJoints& a, const sim::ArmJoints& b, double step_rad) const {
  const int n = std::max(1, int(std::ceil((b - a).cwiseAbs().maxCoeff() / step_rad)));
  for (int i = 1; i <= n; ++i) {
    if (!Valid(a + (b - a) * (double(i) / n))) return false;
  }
  return true;
}

}  // namespace hitf::planning
