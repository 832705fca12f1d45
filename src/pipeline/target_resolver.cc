#include "pipeline/target_resolver.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace hitf::pipeline {
namespace {

constexpr double kRoomSteps_m[] = {0.05, 0.035, 0.02, 0.01};  // the extra clearances a spot's room is graded by
constexpr size_t kMaxChecks = 24;        // spots asked of the check per region before giving up on it
constexpr size_t kMakeRoomObjects = 4;   // objects of a full region tried for sliding aside
constexpr size_t kMakeRoomSpots = 3;     // spots tried per object slid and for the object placed

// the object's footprint set down square to the desk at `xy` (its long side along x, or along y)
std::array<geometry::Footprint, 2> SquareShapes(const geometry::Footprint& shape, const Eigen::Vector2d& xy) {
  std::array<geometry::Footprint, 2> out;
  for (int k = 0; k < 2; ++k) {
    out[size_t(k)].center_xy_m = xy;
    out[size_t(k)].half_extents_m = shape.half_extents_m;
    out[size_t(k)].yaw_rad = k * M_PI / 2;
  }
  return out;
}

Target Found(const geometry::Footprint& at, char region) {
  Target t;
  t.found = true;
  t.xy_m = at.center_xy_m;
  t.yaw_rad = at.yaw_rad;
  t.half_extents_m = at.half_extents_m;
  t.region = region;
  return t;
}

// the distance from a point to a region's cell (0 inside)
double DistanceToCell(const geometry::DeskRegion& cell, const Eigen::Vector2d& p) {
  const Eigen::Vector2d d = (cell.min_xy_m - p).cwiseMax(p - cell.max_xy_m).cwiseMax(Eigen::Vector2d::Zero());
  return d.norm();
}

}  // namespace

const perception::Detection* FindDetection(const std::vector<perception::Detection>& scene, const std::string& label) {
  for (const auto& d : scene) {
    if (d.label == label) return &d;
  }
  return nullptr;
}

geometry::Footprint TargetResolver::Shape(const std::string& object, const std::vector<perception::Detection>& scene) {
  if (const auto* d = FindDetection(scene, object)) return d->footprint;
  geometry::Footprint unknown;
  unknown.half_extents_m = {0.05, 0.05};
  return unknown;
}

bool TargetResolver::Free(const std::string& object, const geometry::Footprint& candidate, const std::vector<perception::Detection>& scene,
                          double clearance_m) const {
  if (!desk_.Contains(candidate, edge_margin_m_ + (clearance_m - clearance_m_) / 2)) return false;
  for (const auto& d : scene) {
    if (d.label != object && candidate.Overlaps(d.footprint, clearance_m)) return false;
  }
  return true;
}

std::optional<std::string> TargetResolver::Refused(const std::string& object, const geometry::Footprint& at,
                                                   const std::vector<perception::Detection>& scene, double revision) const {
  if (!check_) return std::nullopt;
  return check_->WhyNot(object, at, scene, revision);
}

Target TargetResolver::NextTo(const std::string& object, const std::string& anchor, const std::vector<perception::Detection>& scene,
                              double revision) const {
  Target t;
  const perception::Detection* other = FindDetection(scene, anchor);
  if (!other) {
    t.reason = "the anchor " + anchor + " is not on the desk";
    return t;
  }
  const geometry::Footprint shape = Shape(object, scene);
  const Eigen::Vector2d a = other->footprint.center_xy_m;
  const auto anchor_region = desk_.RegionAt(a.x(), a.y());
  // rings of spots around the anchor: its reach and the object's along each direction, plus clearance
  std::optional<Target> elsewhere;
  std::string refused;
  size_t checks = 0;
  for (int ring = 0; ring < 4; ++ring) {
    for (int k = 0; k < 8; ++k) {
      const double angle = M_PI * (k < 4 ? k : k - 4 + 0.5) / 2.0;  // the four sides first, then the diagonals
      const Eigen::Vector2d dir(std::cos(angle), std::sin(angle));
      for (const auto& candidate : SquareShapes(shape, a)) {
        geometry::Footprint c = candidate;
        c.center_xy_m = a + dir * (other->footprint.Reach(dir) + c.Reach(dir) + clearance_m_ + 0.005 + 0.03 * ring);
        if (!Free(object, c, scene, clearance_m_)) continue;
        const auto region = desk_.RegionAt(c.center_xy_m.x(), c.center_xy_m.y());
        if (region != anchor_region && elsewhere) continue;
        if (++checks > kMaxChecks) break;
        if (auto why = Refused(object, c, scene, revision)) {
          refused = *why;
          continue;
        }
        if (region == anchor_region) return Found(c, anchor_region.value_or(0));
        elsewhere = Found(c, region.value_or(0));
      }
    }
  }
  if (elsewhere) return *elsewhere;
  t.reason = "no free spot beside " + anchor + (refused.empty() ? "" : " the arm can use (" + refused + ")");
  return t;
}

std::vector<TargetResolver::Candidate> TargetResolver::RegionCandidates(const std::string& object, const geometry::DeskRegion& cell,
                                                                        const std::vector<perception::Detection>& scene) const {
  const geometry::Footprint shape = Shape(object, scene);
  const Eigen::Vector2d c = desk_.LetterToCoord().at(cell.letter).head<2>();
  std::vector<Candidate> out;
  // a spiral of 1.5 cm steps from letter_to_coord, with the footprint centre inside the cell
  for (int ring = 0; ring < 16; ++ring) {
    const int n = ring == 0 ? 1 : 8 * ring;
    for (int k = 0; k < n; ++k) {
      const double angle = 2 * M_PI * k / n;
      const Eigen::Vector2d p = c + 0.015 * ring * Eigen::Vector2d(std::cos(angle), std::sin(angle));
      if (p.x() < cell.min_xy_m.x() || p.y() < cell.min_xy_m.y() || p.x() > cell.max_xy_m.x() || p.y() > cell.max_xy_m.y()) continue;
      for (const auto& candidate : SquareShapes(shape, p)) {
        if (!Free(object, candidate, scene, clearance_m_)) continue;
        Candidate cand{candidate, 0, int(out.size())};
        for (double room : kRoomSteps_m) {
          if (Free(object, candidate, scene, clearance_m_ + 2 * room)) {
            cand.room_m = room;
            break;
          }
        }
        out.push_back(cand);
      }
    }
  }
  // the most room first; among equals, the spiral's order (nearest letter_to_coord)
  std::stable_sort(out.begin(), out.end(), [](const Candidate& a, const Candidate& b) { return a.room_m > b.room_m; });
  return out;
}

Target TargetResolver::InRegion(const std::string& object, char region, const std::vector<perception::Detection>& scene,
                                double revision) const {
  Target t;
  const geometry::DeskRegion* cell = desk_.Region(region);
  if (!cell) {
    t.reason = std::string("no desk region '") + region + "'";
    return t;
  }
  const auto candidates = RegionCandidates(object, *cell, scene);
  std::string refused;
  for (size_t i = 0; i < candidates.size() && i < kMaxChecks; ++i) {
    auto why = Refused(object, candidates[i].at, scene, revision);
    if (!why) return Found(candidates[i].at, region);
    refused = *why;
  }
  t.reason = candidates.empty() ? std::string("region ") + region + " has no free spot"
                                : std::string("region ") + region + " has " + std::to_string(candidates.size()) +
                                      " free spot(s), none the arm can use (" + refused + ")";
  return t;
}

Target TargetResolver::MakeRoom(const std::string& object, char region, const std::vector<perception::Detection>& scene,
                                double revision) const {
  Target none;
  const geometry::DeskRegion* cell = desk_.Region(region);
  if (!cell) return none;
  // the region's other objects, smallest first: the easiest to slide aside
  std::vector<const perception::Detection*> movable;
  for (const auto& d : scene) {
    if (d.label != object && desk_.RegionAt(d.footprint.center_xy_m.x(), d.footprint.center_xy_m.y()) == region) movable.push_back(&d);
  }
  std::stable_sort(movable.begin(), movable.end(), [](const perception::Detection* a, const perception::Detection* b) {
    return a->footprint.half_extents_m.prod() < b->footprint.half_extents_m.prod();
  });
  if (movable.size() > kMakeRoomObjects) movable.resize(kMakeRoomObjects);
  for (const auto* moved : movable) {
    // the desk without it: spots for the object there
    std::vector<perception::Detection> without;
    for (const auto& d : scene) {
      if (&d != moved) without.push_back(d);
    }
    const auto spots = RegionCandidates(object, *cell, without);
    for (size_t i = 0; i < spots.size() && i < kMakeRoomSpots; ++i) {
      // the object at its spot (as it will be), and a spot in the region for the one slid aside
      std::vector<perception::Detection> with_object = without;
      perception::Detection placed;
      placed.label = object;
      placed.footprint = spots[i].at;
      with_object.push_back(placed);
      with_object.push_back(*moved);  // where it is now (its own footprint is ignored for itself)
      const auto aside = RegionCandidates(moved->label, *cell, with_object);
      for (size_t j = 0; j < aside.size() && j < kMakeRoomSpots; ++j) {
        std::vector<perception::Detection> after = without;
        perception::Detection slid = *moved;
        slid.footprint = aside[j].at;
        slid.position_world_m.head<2>() = aside[j].at.center_xy_m;
        if (Refused(moved->label, aside[j].at, scene, revision)) continue;
        after.push_back(slid);
        if (!Free(object, spots[i].at, after, clearance_m_) || Refused(object, spots[i].at, after, -1)) continue;
        Target t = Found(spots[i].at, region);
        t.make_room.push_back({moved->label, aside[j].at.center_xy_m, aside[j].at.yaw_rad, aside[j].at.half_extents_m});
        return t;
      }
    }
  }
  return none;
}

Target TargetResolver::InRegionOrNearest(const std::string& object, char region, const std::vector<perception::Detection>& scene,
                                         double revision, bool make_room) const {
  Target in = InRegion(object, region, scene, revision);
  if (in.found || !desk_.Region(region)) return in;
  if (make_room) {
    Target room = MakeRoom(object, region, scene, revision);
    if (room.found) return room;
  }
  // the nearest region first (by the distance between the cells' centres), then its best spot
  const geometry::DeskRegion& cell = *desk_.Region(region);
  std::vector<const geometry::DeskRegion*> others;
  for (const auto& r : desk_.regions) {
    if (r.letter != region) others.push_back(&r);
  }
  std::stable_sort(others.begin(), others.end(), [&](const geometry::DeskRegion* a, const geometry::DeskRegion* b) {
    return DistanceToCell(cell, a->center_xy_m) < DistanceToCell(cell, b->center_xy_m);
  });
  for (const auto* r : others) {
    Target near = InRegion(object, r->letter, scene, revision);
    if (!near.found) continue;
    near.reason = in.reason + (make_room ? "; no room could be made: " : "; ") + "the nearest spot is in region " + std::string(1, r->letter);
    return near;
  }
  in.reason += make_room ? "; no room could be made, and no other region has a spot" : "; no other region has a spot";
  return in;
}

}  // namespace hitf::pipeline
