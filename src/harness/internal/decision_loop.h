// The system's turn in an episode run: at a tidy, decide -> execute -> rate for every object the
// pipeline takes up, with the baselines asked at the same decision points and one decision row
// each. The rater (the seated user's hidden rules) and the strata read ground truth; the system
// under test does not.
#pragma once

#include <memory>
#include <optional>
#include <set>
#include <string>

#include "harness/internal/episode_state.h"
#include "harness/internal/feasibility.h"
#include "harness/internal/recorder.h"
#include "harness/internal/sensing.h"
#include "reasoning/reasoning.h"

namespace hitf::harness::internal {

/// One run's decisions. Not thread-safe; one per run.
class DecisionLoop {
 public:
  /// The policy under test decides through the state's pipeline; the baselines are built here when
  /// the options ask for them.
  DecisionLoop(EpisodeState& state, Sensing& sensing, Recorder& recorder);

  /// The tidy at step `index`: every object the pipeline takes up is decided, executed and rated
  /// by the seated user; an object perception missed gets a row rated 1.
  void Tidy(int index);

 private:
  void DecideAndExecute(int index, const UserProfile& rater, const std::string& label, std::set<std::string>& expected);
  void Execute(const std::string& label, const std::string& object, const pipeline::Decision& d, const perception::Observation& obs,
               const std::optional<std::string>& believed, DecisionRow& row, bool& placed);
  planning::ExecutionOutcome PlaceOnce(const std::string& label, const std::string& object, const geometry::Footprint& at,
                                       const perception::Observation& obs, DecisionRow& row);
  bool SlideAside(const pipeline::MakeRoomMove& move, const perception::Observation& obs, DecisionRow& row);
  bool SeenAt(const perception::Observation& look, const geometry::Footprint& at) const;
  DecisionRow RowAt(int index, const UserProfile& rater, const std::string& object) const;
  DecisionRow MissedRow(int index, const UserProfile& rater, const std::string& object);
  void RateRest(const UserProfile& rater, const std::string& object, bool placed, DecisionRow& row) const;
  void AskBaselines(const reasoning::PlacementQuery& query, const DecisionRow& row, int index);
  DecisionRow BaselineRow(reasoning::Reasoner& baseline, const reasoning::PlacementQuery& query, const DecisionRow& row, bool draws);
  bool Inferable(const std::string& object, const perception::Observation& obs, const std::optional<std::string>& believed,
                 const UserProfile& rater) const;

  EpisodeState& s_;
  Sensing& sensing_;
  Recorder& recorder_;
  ExecutorFeasibility feasibility_;  // the pipeline's PlacementCheck: the executor's dry run
  std::unique_ptr<reasoning::Reasoner> oracle_, majority_;  // the baselines (when options.baselines)
  std::optional<std::string> truth_;  // the oracle's ground truth for the decision being made
};

}  // namespace hitf::harness::internal
