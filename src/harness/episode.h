// hitf_harness: one episode run (a script acted out under one config), its options and its decision rows.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "common/common.h"
#include "common/stage_clock.h"
#include "identity/identity.h"
#include "harness/scripts.h"
#include "harness/users.h"
#include "perception/perception.h"
#include "pipeline/pipeline.h"
#include "planning/planning.h"
#include "reasoning/reasoning.h"
#include "sim/sim.h"

namespace hitf::harness {

/// How often the random baseline draws at each decision point: its satisfaction is the mean over
/// the draws, which estimates a uniform policy's expectation on these very decisions.
constexpr int kRandomDraws = 16;

/// How an episode run is set up.
struct RunOptions {
  reasoning::AblationConfig config = reasoning::AblationConfig::kS3;
  std::string config_label;  // the config's name in the results (empty: the config's own, "S3")
  std::string perception = "embedded", identity = "embedded", executor = "arm";  // identity: S3's (S1 and S2 use the oracle)
  /// The desk camera's pose as calibrated (camera -> world); absent: the run calibrates the arm
  /// in an empty copy of its scene (CalibrateDeskCamera). The kinematic executor needs none.
  std::optional<Eigen::Isometry3d> calibrated_desk_camera;
  std::filesystem::path perception_models;  // the embedded perception's model folder (empty: assets/models/perception)
  perception::OnnxModelFiles onnx_files;    // the onnx perception's user files
  identity::IdentitySetup identity_setup;   // the identifier's model files, vote and matcher (its truth is the run's)
  double face_rate_hz = 5;                  // face-camera frames per simulated second (every config keeps this cadence)
  int enroll_frames = 10;                   // S3: each person the script seats is enrolled with this many frames (if they consent)
  bool participants_consent = true;         // a profile that states no consent consents (a recruited participant), or not
  bool depth_noise = true;              // the desk camera's depth has a structured-light camera's errors
  uint64_t seed = 0;                    // the run's seed, combined with the script's
  std::optional<std::string> lighting;  // a fixed lighting for the whole run (the script's own switches are skipped)
  double observe_period_s = 0.5;        // how often the system looks at the desk (simulated time)
  double human_move_s = 1.5;            // simulated time a user takes per object moved
  double after_tidy_s = 4.0;            // simulated time the user watches after a tidy (past the stillness window)
  std::filesystem::path store_dir;      // where S3 keeps each run's β file
  std::filesystem::path pictures_dir;   // if set: overview pictures before and after each tidy
  std::filesystem::path video_dir;      // if set: an MP4 of the overview camera per run, with an overlay (user, step, decision,
                                        // rating): a frame per face-camera period (0.2 s), played at twice real time
  bool new_only = false;                // a tidy decides only this task's O_new (the paper protocol)
  bool baselines = true;                // also ask the oracle, random and majority baselines at every reasoner decision
  bool skip_idle_physics = true;        // while everything rests, simulated time advances without stepping (same world; faster)
  bool reuse_resting_looks = true;      // while the desk rests and nothing changed since a look at it at rest, that look stands
                                        // (the camera's noise is not drawn again; same outcomes with the oracle, faster)
  pipeline::CommitPolicy commit_policy = pipeline::CommitPolicy::kTidyUps;  // which settled scenes β keeps (S3)
};

/// How a decision ended: the executor's outcome (planning::ExecutionStatus, by the same names), or
/// what happened instead of an execution. Every row has one; decisions.csv names it.
enum class DecisionOutcome {
  kPlaced, kTargetOccupied, kOffDesk, kOutsideWorkspace, kFellOver, kMissedTarget, kUnknownObject, kNotSeen, kNoIk, kNoPlan,
  kGraspFailed, kDropped, kCollision,  // the executor's outcomes
  kAlreadyInPlace,  // the object already sat where the decision points: nothing to do
  kNoTarget,        // the decided region (or the anchor's side) had no free spot
  kNotPerceived,    // perception never saw the object: nothing decided (rated 1)
  kNotExecuted,     // a baseline's decision, rated and never executed
};
/// The outcome's name ("placed", "no_target", ...).
std::string_view DecisionOutcomeName(DecisionOutcome outcome);
/// The outcome named `name`; InputError(file, field, ...) listing the valid names otherwise.
DecisionOutcome ParseDecisionOutcome(std::string_view name, const std::string& file, const std::string& field);
/// The outcome of an execution that ended with `status`.
DecisionOutcome OutcomeOf(planning::ExecutionStatus status);
/// Whether the executor was asked to carry the decision out (not: already in place, no free
/// target, never perceived, a baseline's).
bool IsAttempt(DecisionOutcome outcome);

/// One placement decision with everything the results files report. `policy` is "policy" for the
/// decision that was executed, or a baseline's name for what that baseline decided at the same
/// point (never executed). `likert` rates the decided region; `execution_likert` where the object
/// came to rest.
struct DecisionRow {
  std::string episode, config, backend, user, believed_user, object, source, lighting;
  std::string perceived;  // the perception's label of the object decided ("" when perception missed it)
  std::string policy = "policy", user_split, stratum;  // stratum: "inferable" | "not_inferable" (reasoner decisions)
  int session = 0;                                      // the sessions protocol: the session (1-based); 0 elsewhere
  uint64_t seed = 0;
  int step = 0;
  bool is_new = false, fallback = false, already_in_place = false;
  std::string next_to, decided_region, target_region, failure, fallback_reason;
  DecisionOutcome status = DecisionOutcome::kNotExecuted;
  std::string analysis, rationale;  // the reasoner's lines 1 and 3 (empty for history decisions)
  double target_x_m = 0, target_y_m = 0, rest_x_m = 0, rest_y_m = 0;
  std::string rest_region, preferred_region;
  int likert = 1, distance = -1;                       // the decision's rating (region decided vs preferred)
  int execution_likert = 1, execution_distance = -1;   // the execution's rating (where it came to rest)
  double draws_mean_likert = 0;  // the random baseline: the mean rating of its kRandomDraws draws here (the first is `likert`)
  double latency_ms = 0, perception_ms = 0, memory_ms = 0, reasoning_ms = 0;
  std::string grasp;                                     // the arm's grasp ("pinch" | "suction"; "" otherwise)
  double plan_ms = 0, execution_sim_s = 0, execution_wall_s = 0;  // the executor's planning, simulated and wall time
  std::string target_note;  // why the target lies outside the decided region, or which objects were slid aside first
  int made_room = 0;        // objects slid aside in the region before placing (each through the executor)
  bool retried = false;     // the desk look after the placement did not find it at its target: placed again once
  bool confirmed = false;   // the desk look after the (last) placement found the object at its target
  nlohmann::json ToJson() const;
  /// Reads a row back from ToJson's form (a decisions.jsonl line); InputError naming `where`.
  static DecisionRow FromJson(const nlohmann::json& json, const std::string& where);
  /// The ToJson fields that hold wall-clock times (they differ between otherwise identical runs).
  static const std::vector<std::string>& WallClockFields();
};

/// What an episode run produced.
/// The face vote judged window by window inside a run: each face frame once the person seated has
/// sat for a full window (W frames), against who sits.
struct IdentityWindows {
  int genuine = 0;        // windows with an enrolled, consenting person seated
  int false_rejects = 0;  // ... in which the vote did not confirm them
  int misidentified = 0;  // ... in which it confirmed someone else
  int impostor = 0;       // windows with a stranger or a refuser seated
  int false_accepts = 0;  // ... in which it confirmed anyone
  /// The counts by name, as run.json keeps them per run.
  nlohmann::json ToJson() const;
  /// The counts of ToJson's object (missing keys count 0).
  static IdentityWindows FromJson(const nlohmann::json& json);
  /// Adds another run's counts.
  IdentityWindows& operator+=(const IdentityWindows& other);
};

struct EpisodeResult {
  std::vector<DecisionRow> decisions;
  double sim_time_s = 0, wall_s = 0;
  int snapshots_committed = 0;
  nlohmann::json calibration;       // the desk camera's calibration the run used (CalibrationResult::ToJson), or null
  std::vector<std::string> events;  // "12.5 O_new perfume_pink_glass", for inspection
  int phantom_decisions = 0;        // decisions on a label whose detection, in the look the decision used, lies on no object (not rated)
  int extra_decisions = 0;          // decisions on an object already decided in the same tidy, or taken for new when it is not (not rated)
  int reused_looks = 0;             // looks answered by the last look at the resting desk (RunOptions::reuse_resting_looks)
  int face_frames = 0;              // face-camera frames the identifier looked at
  IdentityWindows identity_windows;  // the vote against who sits (frames the identifier looked at)
  int stranger_writes = 0;          // β rows (snapshots, robot actions) written while a stranger or a refuser sat
  std::string renderer;             // the GL backend and renderer the perception used
  StageClock stages;                // where the run's wall-clock time went (run.json's "stages_s"; see kRunStages)
};

/// The stages an episode run times (EpisodeResult::stages), in the order the summary lists them,
/// each with what it holds. Only "arm" holds time of another stage's kind (its own physics and
/// planning); the rest of a run's wall time (the users' moves, the rater, bookkeeping) is "other".
struct RunStage {
  const char* name;
  const char* holds;
};
inline constexpr RunStage kRunStages[] = {
    {"setup", "the world built, the desk camera calibrated, the store opened, faces enrolled"},
    {"desk_render", "the desk camera's RGB-D and segmentation rendered"},
    {"depth_noise", "the depth camera's errors applied"},
    {"perception", "detections from a desk look"},
    {"scene_events", "the pipeline's scene events and the snapshots it commits to β"},
    {"face_render", "the face camera rendered"},
    {"identity", "the identifier on a face frame (detection, embedding, vote)"},
    {"physics", "the world stepped between the arm's motions (the users' moves, settling, waits)"},
    {"decide", "the policy's decisions (memory and reasoning)"},
    {"baselines", "the oracle, random and majority baselines decided and rated"},
    {"arm", "the executor: planning and the arm's motions through dynamics, room made"},
};

/// What the oracle perception is told about a library object (its class word and attributes).
perception::ObjectTruth ObjectTruthOf(const sim::ObjectInfo& info);

/// The oracle perception's ground truth for `world`: its segmentation labels, its objects'
/// attributes, and per frame what `truth_now` returns (the true labels and clean depth of the frame
/// just rendered).
perception::OracleTruth OracleTruthOf(const sim::World& world, std::function<perception::TruthFrame()> truth_now);

/// Calibrates the desk camera of `scene` the way a run does: the arm moved through `poses` poses in
/// an empty copy of the scene (seeded by `seed`), the gripper's marker seen in the desk camera's
/// depth with `noise_m` of noise per axis, camera -> base fitted by Umeyama. Throws
/// std::runtime_error when no GL context can be had.
planning::CalibrationResult CalibrateDeskCamera(const sim::SceneManifest& scene, const sim::ObjectLibrary& library, uint64_t seed,
                                                int poses = 20, double noise_m = 0.001);
/// The seed of the desk camera's calibration of the scene named `scene` in an ablation: one fit per
/// scene, the same in every run and shard (and in the arm study from perceived poses).
inline uint64_t DeskCalibrationSeed(const std::string& scene) { return SubSeed(0, "calibration." + scene); }

/// Runs one episode under one config with `reasoner`. Throws InputError for bad scripts and
/// std::runtime_error when no GL context can be had (the oracle perception renders).
/// `renderer_between_runs`, when given, carries one GL context from run to run: the run rebinds
/// the renderer it holds (if any) to its own world and leaves it there at the end, so a worker's
/// episodes share one context and the driver's compiled shaders. One thread at a time.
EpisodeResult RunEpisode(const EpisodeScript& script, const std::map<std::string, UserProfile>& users, const RunOptions& options,
                         reasoning::Reasoner& reasoner, const sim::ObjectLibrary& library,
                         std::unique_ptr<sim::Renderer>* renderer_between_runs = nullptr);

}  // namespace hitf::harness
