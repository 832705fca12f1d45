// hitf_pipeline: the paper's decision rule wired together. Scene events from perception in
// simulated time (O_initial, O_new after the grace, O_moved, I_changed after stillness), the
// exchange cache α, the per-user store β, the history map, the reasoner, and the resolution of
// "place next to X" or a region into a free spot on the desk.
#pragma once

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "memory/memory.h"
#include "perception/perception.h"
#include "reasoning/reasoning.h"
#include "geometry/geometry.h"
#include "pipeline/target_resolver.h"

namespace hitf::pipeline {

// ---------------------------------------------------------------------------------------------
// Scene events

enum class SceneEventKind { kInitial, kNew, kMoved, kChanged };
std::string_view SceneEventKindName(SceneEventKind kind);

/// An event in simulated time with the objects it concerns (for kChanged: every object seen).
struct SceneEvent {
  SceneEventKind kind = SceneEventKind::kInitial;
  double sim_time_s = 0;
  std::vector<std::string> objects;
};

/// The event windows of the paper.
struct EventTiming {
  double new_grace_s = 5.0;       // an object first seen this long after the task start is O_new
  double stillness_s = 3.0;       // I_changed once nothing moved for this long after a change
  double move_threshold_m = 0.02; // a displacement above this is O_moved
};

/// Turns observations into scene events. A label is new once per task (object_memory's is_new);
/// labels first seen inside the grace window join the initial scene. I_changed follows O_moved,
/// an object leaving the view, or objects joining the initial scene after its first look (a user
/// setting the desk up), once the scene has been still for the stillness window; an O_new alone
/// does not make one (a new object is the reasoner's to place).
class SceneEventTracker {
 public:
  explicit SceneEventTracker(EventTiming timing = {}) : timing_(timing) {}
  /// A new task starts at `sim_time_s`: the per-task object memory is cleared.
  void StartTask(double sim_time_s);
  /// Processes one observation; returns the events it caused, in order.
  std::vector<SceneEvent> Update(const perception::Observation& observation);
  /// Labels that were O_new in this task.
  const std::set<std::string>& new_objects() const { return new_objects_; }
  const EventTiming& timing() const { return timing_; }
  /// True while a change waits for the stillness window (an I_changed is due).
  bool change_pending() const { return change_pending_; }

 private:
  EventTiming timing_;
  double task_start_s_ = 0;
  bool started_ = false, initial_emitted_ = false, change_pending_ = false;
  double last_change_s_ = 0;
  memory::ObjectMemory object_memory_;
  std::map<std::string, Eigen::Vector2d> last_xy_;
  std::set<std::string> new_objects_;
};

// ---------------------------------------------------------------------------------------------
// What a reasoner is shown

/// The scene as a reasoner may see it: each detection becomes its class word and attribute tags,
/// namesakes told apart by position, left to right ("cup", "cup 2"); labels (library names) never
/// reach a reasoner. `label_of` maps each view name back to its detection.
struct ReasonerScene {
  std::vector<reasoning::ObjectView> objects;
  std::map<std::string, std::string> label_of;
};
/// The desk objects other than `exclude` that lie in a region, as views.
ReasonerScene ViewScene(const std::vector<perception::Detection>& detections, const geometry::Desk& desk, const std::string& exclude);
/// The class word and attribute tags of one detection (the new object's view: no instance number).
reasoning::ObjectView ViewOf(const perception::Detection& detection);

// ---------------------------------------------------------------------------------------------
// The decision rule

/// One decision for one object at a tidy trigger.
struct Decision {
  std::string object, user;
  std::optional<reasoning::PlacementQuery> query;  // what the reasoner was asked (before VisibleQuery); for baselines
  bool is_new = false;                   // an O_new of this task
  std::string source;                    // "history" (argmax freq) or "reasoner"
  std::optional<reasoning::PlacementDecision> reasoning;  // when the reasoner decided
  char decided_region = 0;               // the region the decision points to
  Target target;
  bool already_in_place = false;         // the object already sits where the decision points
  std::string failure;                   // no decision or no free target
  double perception_ms = 0, memory_ms = 0, reasoning_ms = 0;
  double latency_ms() const { return perception_ms + memory_ms + reasoning_ms; }
};

/// Which objects a tidy trigger decides.
enum class DecideScope {
  kNewOnly,  // only this task's O_new (the paper: the LLM runs only when O_new is present)
  kAll,      // every object on the desk, new ones first
};

/// Which settled scenes (I_changed) β keeps for the active user.
enum class CommitPolicy {
  kEveryChange,  // the paper's rule: every I_changed is committed
  kTidyUps,      // the user's tidy-ups: the first settled scene of each visit (the desk as they set it
                 // up), the first one after each tidy (the robot's placements, with the user's
                 // corrections when they make them at once) and the last one before they leave;
                 // working states in between, a mess included, are not kept
};
/// "every_change" | "tidy_ups"; InputError naming `field` otherwise.
CommitPolicy ParseCommitPolicy(std::string_view name, const std::string& field = "--commit-policy");
std::string_view CommitPolicyName(CommitPolicy policy);

struct PipelineOptions {
  reasoning::AblationConfig config = reasoning::AblationConfig::kS3;
  EventTiming timing;
  std::string episode;  // recorded with β snapshots
  DecideScope scope = DecideScope::kAll;
  CommitPolicy commit_policy = CommitPolicy::kEveryChange;
};

/// The decision pipeline of one episode run. S3 keeps a β store (history map and summary); S1
/// and S2 run without one. Not thread-safe.
class DecisionPipeline {
 public:
  /// `store` must outlive the pipeline; pass nullptr for S1/S2 (InputError if S3 has none).
  DecisionPipeline(PipelineOptions options, reasoning::Reasoner& reasoner, memory::Store* store, const geometry::Desk& desk);

  memory::ExchangeCache& alpha() { return alpha_; }
  /// Targets are asked of `check` (nullptr: geometry alone): the robot's feasibility. Not owned.
  void SetPlacementCheck(PlacementCheck* check) { resolver_.SetCheck(check); }
  const SceneEventTracker& tracker() const { return tracker_; }

  /// A task starts (a user sat down): α's task namespace is reset and the tracker restarts.
  void StartTask(double sim_time_s);
  /// One observation with the user identity believes is present. A change of user flushes α's
  /// task namespace and the history map; settled scenes go to β for that user (S3) as the commit
  /// policy says.
  std::vector<SceneEvent> Observe(const perception::Observation& observation, const std::optional<std::string>& active_user);
  /// The objects a tidy trigger decides, in order: this task's O_new, then (scope kAll) every other
  /// object on the desk.
  std::vector<std::string> TidySet(const perception::Observation& observation) const;
  /// The decision rule for one object: O_new -> reasoner (with the history summary in S3);
  /// otherwise the history map in S3 (the reasoner if the object has no history); in S1/S2 the
  /// reasoner with the current scene. Writes α's recommendation keys.
  Decision Decide(const std::string& object, const perception::Observation& observation, const std::optional<std::string>& user);
  /// A decided object's target again on a new look (after room was made for it, or the attempt
  /// failed): a spot in `region`, else the nearest one outside it; no further room is made.
  Target Retarget(const std::string& object, char region, const perception::Observation& observation) const {
    return resolver_.InRegionOrNearest(object, region, observation.detections, observation.sim_time_s, /*make_room=*/false);
  }
  /// Marks the end of a trigger (α's flags back to 0); under kTidyUps the next settled scene is the
  /// tidy's outcome and is committed.
  void FinishTrigger(double sim_time_s);
  int snapshots_committed() const { return snapshots_committed_; }
  /// Logs what the robot did about one decision to β as a robot_action record (as the paper's
  /// Records do): the object's label as the task, the target region, the executor's status and the
  /// decision latency. Nothing without a store, a user, or the user's history consent.
  void RecordExecution(const std::optional<std::string>& user, const std::string& label, char target_region,
                       std::string_view status, double latency_s, double sim_time_s);

 private:
  void SwitchUser(const std::optional<std::string>& user);
  void Commit(const perception::Observation& observation, const std::string& user);
  PipelineOptions options_;
  reasoning::Reasoner& reasoner_;
  memory::Store* store_;
  std::optional<memory::HistoryPolicy> policy_;
  const geometry::Desk& desk_;
  TargetResolver resolver_;
  memory::ExchangeCache alpha_;
  SceneEventTracker tracker_;
  std::optional<std::string> user_;
  int snapshots_committed_ = 0;
  std::optional<perception::Observation> unsaved_;  // kTidyUps: the latest settled scene not yet committed
  bool after_trigger_ = false;                      // kTidyUps: the next settled scene is a tidy's outcome
  bool first_of_visit_ = false;                     // kTidyUps: the next settled scene is the visit's set-up
  double trigger_time_s_ = 0;
};

}  // namespace hitf::pipeline
