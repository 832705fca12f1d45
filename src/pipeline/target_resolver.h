// hitf_pipeline: where a decided object goes. "Place next to X" or a region becomes a spot on the
// desk among the perceived footprints: free of the others, with the most room around it first, and
// (where the harness hands in a PlacementCheck) one the robot can reach and let go of. A region
// with no such spot is made room in (one of its objects slid aside); only where that is
// impossible does the object go to the nearest spot outside it, and the target says why.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "geometry/geometry.h"
#include "perception/perception.h"

namespace hitf::pipeline {

/// What the robot can do, as the pipeline may ask it: can `object` (a detection of `scene`) be
/// set down with its footprint at `at` among the scene's other objects? The harness hands in one
/// built on the executor (IK, room for the fingers, a free pre-place pose), the way OMPL's planners
/// ask a StateValidityChecker: the pipeline links no planner.
class PlacementCheck {
 public:
  virtual ~PlacementCheck() = default;
  /// std::nullopt where it can (or where nothing about `at` is the matter: the object cannot be
  /// taken where it stands, which the executor reports when asked to place it); otherwise why not. Equal non-negative `revision`s name the same
  /// scene (an implementation may cache its answers per revision); a negative one, a scene that
  /// does not exist yet (after a move the pipeline plans), never cached.
  virtual std::optional<std::string> WhyNot(const std::string& object, const geometry::Footprint& at,
                                            const std::vector<perception::Detection>& scene, double revision) = 0;
};

/// The detection labelled `label` in `scene`, or nullptr.
const perception::Detection* FindDetection(const std::vector<perception::Detection>& scene, const std::string& label);

/// An object moved aside to make room: where its footprint goes (it stays in its region).
struct MakeRoomMove {
  std::string object;  // the perceived label
  Eigen::Vector2d xy_m = Eigen::Vector2d::Zero();
  double yaw_rad = 0;
  Eigen::Vector2d half_extents_m = Eigen::Vector2d::Zero();
};

/// Where a decided object should go.
struct Target {
  bool found = false;
  Eigen::Vector2d xy_m = Eigen::Vector2d::Zero();  // where the object's footprint centre goes
  double yaw_rad = 0;                              // the footprint's orientation there
  Eigen::Vector2d half_extents_m = Eigen::Vector2d::Zero();  // the footprint as perceived
  char region = 0;
  std::string reason;  // when !found: why no spot exists; when found outside the decided region: why
  std::vector<MakeRoomMove> make_room;  // moves to make first (the spot is free once they are done)
};

/// Finds spots on the desk among the perceived objects' footprints. Objects are set down square to
/// the desk (footprint yaw 0 or 90 degrees), whichever fits.
class TargetResolver {
 public:
  TargetResolver(const geometry::Desk& desk, double clearance_m = 0.015, double edge_margin_m = 0.03)
      : desk_(desk), clearance_m_(clearance_m), edge_margin_m_(edge_margin_m) {}
  /// Every spot is also asked of `check` (nullptr: geometry alone). Not owned.
  void SetCheck(PlacementCheck* check) { check_ = check; }
  /// A spot for `object` beside `anchor`: the sides of the anchor at a lateral offset of the two
  /// footprints' reaches plus clearance, the anchor's own region first, then farther rings.
  Target NextTo(const std::string& object, const std::string& anchor, const std::vector<perception::Detection>& scene,
                double revision = 0) const;
  /// A spot in a region: of the free ones (a spiral from letter_to_coord inside the region's cell),
  /// those with the most room around them first.
  Target InRegion(const std::string& object, char region, const std::vector<perception::Detection>& scene, double revision = 0) const;
  /// InRegion, or room made in the region by sliding one of its objects to another spot in it
  /// (unless `make_room` is false), or (where neither works) the spot nearest the region outside
  /// it, with the reason.
  Target InRegionOrNearest(const std::string& object, char region, const std::vector<perception::Detection>& scene,
                           double revision = 0, bool make_room = true) const;

 private:
  struct Candidate {
    geometry::Footprint at;
    double room_m = 0;  // the extra clearance it keeps from the others and the desk edge
    int order = 0;      // its place in the spiral
  };
  bool Free(const std::string& object, const geometry::Footprint& candidate, const std::vector<perception::Detection>& scene,
            double clearance_m) const;
  std::vector<Candidate> RegionCandidates(const std::string& object, const geometry::DeskRegion& cell,
                                          const std::vector<perception::Detection>& scene) const;
  /// nullopt if the check (if any) accepts; its answer otherwise.
  std::optional<std::string> Refused(const std::string& object, const geometry::Footprint& at, const std::vector<perception::Detection>& scene,
                                     double revision) const;
  Target MakeRoom(const std::string& object, char region, const std::vector<perception::Detection>& scene, double revision) const;
  static geometry::Footprint Shape(const std::string& object, const std::vector<perception::Detection>& scene);
  const geometry::Desk& desk_;
  double clearance_m_, edge_margin_m_;
  PlacementCheck* check_ = nullptr;
};

}  // namespace hitf::pipeline
