// The objects of a World as its MJCF is composed: their layout on the desk and their MJCF
// elements. Shared by world.cc and world_objects.cc.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "sim/sim.h"

namespace hitf::sim::internal {

/// One object of a world as laid out: its pose on the desk, or parked off it.
struct PlacedObject {
  const ObjectInfo* info = nullptr;
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
  double yaw = 0;
  bool parked = false;  // off the desk at its ParkSpot
};

/// Fixed poses first (checked), then collision-free samples on the desk top from the layout RNG;
/// `where` names the source of `wanted` in errors.
std::vector<PlacedObject> LayOut(const Desk& desk, const ObjectLibrary& lib, const std::vector<ObjectPlacement>& wanted,
                                 uint64_t seed, const std::string& where);

/// The MJCF materials for one object's parts (one per distinct colour/material pair).
std::string ObjectAssetsXml(const ObjectInfo& info, const ObjectLibrary& lib);

/// The MJCF free body for one object: its origin at `pos`, turned by `yaw_rad`.
std::string ObjectBodyXml(const ObjectInfo& info, const ObjectLibrary& lib, const Eigen::Vector3d& pos, double yaw_rad);

/// Where the i-th object of a world waits off the desk: a row of spots 0.5 m apart on the floor,
/// 6 m behind the robot.
Eigen::Vector3d ParkSpot(size_t i);

}  // namespace hitf::sim::internal
