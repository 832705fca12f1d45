// The robot's side of target choice: the pipeline asks whether an object can be set down at a
// spot, and the executor answers from the scene as perceived (its Check: IK, room for the fingers,
// a free pre-place pose), moving nothing. Answers are cached per scene revision, so a decision
// that weighs many spots asks the arm once per spot.
#pragma once

#include <map>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "pipeline/target_resolver.h"
#include "planning/planning.h"
#include "sim/sim.h"

namespace hitf::harness::internal {

/// What the executor is asked for `label` (a detection of `detections`) to go to `at`: the
/// object as seen, named `object` for the executor, and the other detections as obstacles under
/// their perceived labels.
planning::PlaceRequest PlaceRequestFor(const std::string& label, const std::string& object, const geometry::Footprint& at,
                                       const std::vector<perception::Detection>& detections);

/// A PlacementCheck answered by an executor on a world's arm: a spot is refused for what the arm
/// cannot do there; an object it cannot take where it stands refuses no spot. Not thread-safe.
class ExecutorFeasibility : public pipeline::PlacementCheck {
 public:
  /// Both must outlive this object.
  ExecutorFeasibility(const sim::World& world, planning::Executor& executor) : world_(world), executor_(executor) {}
  std::optional<std::string> WhyNot(const std::string& object, const geometry::Footprint& at,
                                    const std::vector<perception::Detection>& scene, double revision) override;

 private:
  using Key = std::tuple<std::string, long, long, long>;  // label, x and y in mm, yaw in 0.1 degrees
  const sim::World& world_;
  planning::Executor& executor_;
  double revision_ = -1;
  std::map<Key, std::optional<std::string>> cache_;  // for revision_
  std::set<std::string> untakeable_;                 // for revision_: objects the arm cannot take where they stand
};

}  // namespace hitf::harness::internal
