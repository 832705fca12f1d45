// hitf_harness: the benchmark around the pipeline. Simulated users with hidden placement rules,
// scripted multi-user episodes, the rater that turns placements into Likert scores, the episode
// runner, and the ablation over S1/S2/S3 with its results folder.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "identity/identity.h"
#include "perception/perception.h"
#include "pipeline/pipeline.h"
#include "planning/planning.h"
#include "reasoning/reasoning.h"
#include "sim/sim.h"

namespace hitf::harness {

// ---------------------------------------------------------------------------------------------
// Simulated users

/// One rule of a user's hidden preference: every listed attribute must match (category, color,
/// shape, material, function, name); an empty `when` matches anything.
struct PlacementRule {
  std::map<std::string, std::string> when;
  char region = 'E';
};

/// A simulated user (scenes/users/*.json). The system under test never reads this: only the
/// simulated user (when arranging) and the rater do.
struct UserProfile {
  std::string user_id, display_name;
  sim::FaceAppearance face;
  std::vector<PlacementRule> rules;  // first match wins; the last rule matches anything
  double arrange_jitter_m = 0.02;    // spread of where the user puts things inside a region
  bool consent_history = true;       // "consent": {"history": ..., "biometric": ...}: what the person agrees to
  bool consent_biometric = true;     // ... when asked at enrollment (without it no face template is stored)
  std::string source;                // the file it came from
  std::string split;                 // "dev" or "test": the folder it came from (scenes/users/dev/...); "" elsewhere

  /// Reads and validates a profile; InputError naming the file and field (unknown keys or
  /// attributes, a region outside A-I, no catch-all last rule).
  static UserProfile FromJsonFile(const std::filesystem::path& path, const JsonLimits& limits = {});
  /// The region this user wants the object in.
  char PreferredRegion(const sim::ObjectInfo& object) const;
  /// The index of the first rule that matches the object (the rule that places it).
  size_t RuleIndex(const sim::ObjectInfo& object) const;
};

/// Loads one profile file, or every *.json in a folder and in its subfolders dev/ and test/
/// (sorted); a profile in dev/ or test/ gets that split. InputError on duplicates.
std::map<std::string, UserProfile> LoadUsers(const std::filesystem::path& file_or_dir, const JsonLimits& limits = {});

// ---------------------------------------------------------------------------------------------
// Episode scripts

/// One step of a script. Kinds: arrive (user: sits down and starts a task), swap (user: takes the
/// seat from the seated user with no new task, an unannounced change of user), leave, arrange (optionally `objects`: brought from
/// off the desk and arranged), clear (the user packs everything away), scatter (fraction), add
/// (object), remove (object), lighting (preset), wait (seconds), tidy, correct (after a tidy, the
/// seated user moves what they rate 2 or less to where they want it).
struct EpisodeStep {
  std::string kind, user, object, preset;
  std::vector<std::string> objects;  // arrange: objects the user brings to the desk and puts in place
  double fraction = 0, seconds = 0;
  bool earlier_session = false;      // part of a session before the trial, which only β keeps: runs without β skip it
  int session = 0;                   // the sessions protocol: which session (1-based) the step belongs to
};

/// A scripted episode (scenes/episodes/*.json).
struct EpisodeScript {
  std::string name, scene = "desk_default", lighting = "bright";
  uint64_t seed = 0;
  std::vector<std::string> objects;  // on the desk at the start
  std::vector<EpisodeStep> steps;
  std::string source;

  /// Reads and validates a script against the users and the object library; errors name the
  /// file, the step index and the valid choices (unknown step kind, user or object; tidy with
  /// nobody seated; adding an object already on the desk; ...).
  static EpisodeScript FromJsonFile(const std::filesystem::path& path, const std::map<std::string, UserProfile>& users,
                                    const sim::ObjectLibrary& library, const JsonLimits& limits = {});
  /// Every object the episode ever puts on the desk (the start set, then added or arranged ones).
  std::vector<std::string> AllObjects() const;
};

/// Loads one script or every *.json in a folder (sorted by file name).
std::vector<EpisodeScript> LoadEpisodes(const std::filesystem::path& file_or_dir, const std::map<std::string, UserProfile>& users,
                                        const sim::ObjectLibrary& library, const JsonLimits& limits = {});

// ---------------------------------------------------------------------------------------------
// The rater

/// A user's rating of one placement.
struct Rating {
  int likert = 1;          // 1..5
  int distance = -1;       // Manhattan distance on the 3x3 grid; -1 when not on the desk or not placed
  char preferred = 0;      // the user's preferred region
  char rest = 0;           // where the object came to rest (0 off the desk)
  std::string reason;      // "placed", "not placed", "left the desk", "fell over"
};

/// Likert from the distance d between the rest region and the preferred one: d = 0 -> 5,
/// 1 -> 4, 2 -> 2, >= 3 -> 1; 1 if it was not placed, left the desk or fell over.
Rating Rate(const UserProfile& user, const sim::ObjectInfo& object, const sim::ObjectState& rest, bool placed);
/// The Manhattan distance between two region letters of the 3x3 grid A-I.
int RegionDistance(char a, char b);
/// The rater's Likert for a grid distance: 0 -> 5, 1 -> 4, 2 -> 2, >= 3 -> 1.
int LikertOfDistance(int distance);

// ---------------------------------------------------------------------------------------------
// Running episodes

/// The benchmark protocols of `hitf ablation`.
enum class Protocol {
  kPaper,  // the paper's Table 3: a user's own arranged desk, new objects one at a time, only O_new decided
  kTidy,   // scripted multi-user episodes (scenes/episodes), every object decided at each tidy
  kSessions,  // each user's ten sessions with one pool of objects and corrections after each decision: a learning curve
};
/// "paper" | "tidy" | "sessions"; InputError naming `field` otherwise.
Protocol ParseProtocol(std::string_view name, const std::string& field = "--protocol");
std::string_view ProtocolName(Protocol protocol);

/// How the paper protocol builds its trials (see PaperTrials).
struct PaperTrialOptions {
  int trials_per_user = 3;
  int desk_objects = 8;          // the user's arranged desk
  int new_objects = 3;           // brought one at a time, each decided, executed, then taken away
  int history_sessions = 3;      // earlier sessions (other object subsets) before the trial: S3's β
  int history_pool = 10;         // the objects the earlier sessions draw from (none on the trial desk or new)
  int history_objects = 6;       // objects per earlier session, drawn from the pool
  double inferable_share = 0.7;  // the share of new objects built to have same-rule evidence on the desk
  double handover_share = 0.5;   // the share of trials whose user takes the seat from another user unannounced (a swap)
};

/// The paper protocol's trials for each user, as episode scripts ("paper_<user>_t<k>"), from
/// `seed`: earlier sessions with other objects, then the trial desk arranged by the user's own
/// rules, then the new objects. Deterministic in (users, library, options, seed).
std::vector<EpisodeScript> PaperTrials(const std::map<std::string, UserProfile>& users, const sim::ObjectLibrary& library,
                                       const PaperTrialOptions& options, uint64_t seed);

/// How the sessions protocol builds its episodes (see SessionEpisodes).
struct SessionOptions {
  int sessions = 10;
  int pool_objects = 14;  // the user's own things, which recur across sessions
  int desk_objects = 6;   // set up by the user at the start of each session
  int new_objects = 3;    // brought one at a time, decided, executed, corrected by the user, taken away
};

/// One episode per user ("sessions_<user>"): in each session the user sets up the desk with some of
/// their things, then the others arrive one at a time; each is decided, executed and corrected
/// (`correct`), which S3's β keeps. Steps carry their session number. Deterministic in the inputs.
std::vector<EpisodeScript> SessionEpisodes(const std::map<std::string, UserProfile>& users, const sim::ObjectLibrary& library,
                                           const SessionOptions& options, uint64_t seed);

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
  std::string next_to, decided_region, target_region, status, failure, fallback_reason;
  std::string analysis, rationale;  // the reasoner's lines 1 and 3 (empty for history decisions)
  double target_x_m = 0, target_y_m = 0, rest_x_m = 0, rest_y_m = 0;
  std::string rest_region, preferred_region;
  int likert = 1, distance = -1;                       // the decision's rating (region decided vs preferred)
  int execution_likert = 1, execution_distance = -1;   // the execution's rating (where it came to rest)
  double draws_mean_likert = 0;  // the random baseline: the mean rating of its kRandomDraws draws here (the first is `likert`)
  double latency_ms = 0, perception_ms = 0, memory_ms = 0, reasoning_ms = 0;
  std::string grasp;                                     // the arm's grasp ("pinch" | "suction"; "" otherwise)
  double plan_ms = 0, execution_sim_s = 0, execution_wall_s = 0;  // the executor's planning, simulated and wall time
  nlohmann::json ToJson() const;
  /// Reads a row back from ToJson's form (a decisions.jsonl line); InputError naming `where`.
  static DecisionRow FromJson(const nlohmann::json& json, const std::string& where);
  /// The ToJson fields that hold wall-clock times (they differ between otherwise identical runs).
  static const std::vector<std::string>& WallClockFields();
};

/// What an episode run produced.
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
  std::string renderer;             // the GL backend and renderer the perception used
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

/// Runs one episode under one config with `reasoner`. Throws InputError for bad scripts and
/// std::runtime_error when no GL context can be had (the oracle perception renders).
/// `renderer_between_runs`, when given, carries one GL context from run to run: the run rebinds
/// the renderer it holds (if any) to its own world and leaves it there at the end, so a worker's
/// episodes share one context and the driver's compiled shaders. One thread at a time.
EpisodeResult RunEpisode(const EpisodeScript& script, const std::map<std::string, UserProfile>& users, const RunOptions& options,
                         reasoning::Reasoner& reasoner, const sim::ObjectLibrary& library,
                         std::unique_ptr<sim::Renderer>* renderer_between_runs = nullptr);

// ---------------------------------------------------------------------------------------------
// The ablation

/// A disjoint slice of the ablation's grid (config x seed x lighting x episode, in that order of
/// nesting): run i of the grid belongs to shard `index` when i % count == index - 1, so shards
/// interleave and take similar work. 1/1 is the whole grid.
struct ShardSpec {
  int index = 1, count = 1;  // 1-based
  bool Selects(size_t run) const { return int(run % size_t(count)) == index - 1; }
  bool whole() const { return count == 1; }
  std::string Text() const { return std::to_string(index) + "/" + std::to_string(count); }
};
/// "K/N" (1 <= K <= N <= 100000); "env" for a Slurm array task (SLURM_ARRAY_TASK_ID minus
/// SLURM_ARRAY_TASK_MIN plus 1, of SLURM_ARRAY_TASK_COUNT); "env/N" for a Kubernetes Indexed Job
/// (JOB_COMPLETION_INDEX plus 1, of N) or a Slurm array of N tasks. InputError naming `field` (and
/// the variable) otherwise.
ShardSpec ParseShard(std::string_view text, const std::string& field = "--shard");

struct AblationOptions {
  Protocol protocol = Protocol::kPaper;
  pipeline::CommitPolicy commit_policy = pipeline::CommitPolicy::kTidyUps;
  PaperTrialOptions paper;
  SessionOptions sessions;
  std::vector<reasoning::AblationConfig> configs = {reasoning::AblationConfig::kS1, reasoning::AblationConfig::kS2,
                                                    reasoning::AblationConfig::kS3};
  std::filesystem::path users, episodes;   // empty: the shipped scenes/users and scenes/episodes
  int seeds = 1;
  std::vector<std::string> lighting;       // empty: each script's own; else every episode under each, held fixed
  reasoning::ReasonerOptions reasoner;
  /// When set, builds the policy under test (once per config) instead of `reasoner`: how a
  /// program embedding the harness (the Python module) runs a policy of its own. run.json and the
  /// summary then name the reasoner's own backend name.
  std::function<std::unique_ptr<reasoning::Reasoner>()> make_policy;
  std::string perception = "embedded", identity = "embedded", executor = "arm";  // identity: S3's
  bool identity_reference = true;          // also run S3 with the oracle identity ("S3_oracle_identity"), for comparison
  identity::IdentitySetup identity_setup;  // the identifier's model files, vote and matcher
  std::filesystem::path perception_models;  // the embedded perception's model folder (empty: the shipped one)
  perception::OnnxModelFiles onnx_files;    // the onnx perception's user files
  bool depth_noise = true;                 // structured-light depth errors on the desk camera
  std::filesystem::path out;               // the results folder
  bool quick = false;                      // the first 3 episodes (paper: 1 trial per user), 1 seed
  bool pictures = false;                   // overview PNGs before and after each tidy, in out/pictures/
  bool video = false;                      // an MP4 per episode run of the overview camera with an overlay, in out/videos/CONFIG/
  ShardSpec shard;                         // which runs of the grid this run makes (the rest: other shards, hitf merge)
  JsonLimits json_limits;                  // caps on the users' and episodes' files
  nlohmann::json ToJson() const;
};

/// How far an ablation is: runs done of this run's (or shard's) runs, decisions made so far
/// (baselines included), and the run that just finished.
struct AblationProgress {
  int runs_done = 0, runs_total = 0;
  size_t decisions = 0;
  std::string last;  // "S3 paper_bob_t1"
};
using AblationProgressFn = std::function<void(const AblationProgress& progress)>;
/// Progress of the studies: items done, items in all, what just finished.
using ProgressFn = std::function<void(int done, int total, const std::string& what)>;

/// The checks of `options.out` a run makes before anything runs: seeds at least 1, an --out given,
/// no input inside it (the run replaces it whole), and a folder that may be replaced. InputError.
void CheckAblationOutput(const AblationOptions& options);
/// Runs every config x seed x lighting x episode, writes run.json, decisions.csv,
/// decisions.jsonl, summary.json and summary.md into options.out, and returns the summary.
nlohmann::json RunAblation(const AblationOptions& options, const AblationProgressFn& progress = {});
/// Combines results folders of shards of one grid (`hitf ablation --shard K/N`, or the workers of
/// `--jobs`) into `out`, whose summary is the one the unsharded run writes (wall-clock figures
/// aside): the runs and decisions in grid order, the stores and policy logs copied, the tables
/// computed again. InputError when a folder is not an ablation's, the folders come from different
/// grids, options or code, or two hold the same run. Folders that do not cover the grid give a
/// summary of the runs they hold, marked "complete": false. Writes through a staged folder.
struct MergeOptions {
  JsonLimits limits;             // caps on the folders' files
  std::optional<double> wall_s;  // the summary's wall time; default: the longest folder's (shards run side by side)
};
nlohmann::json MergeAblation(const std::vector<std::filesystem::path>& folders, const std::filesystem::path& out,
                             const MergeOptions& options = {});

/// The summary tables as markdown (what summary.md holds and the CLI prints).
std::string SummaryMarkdown(const nlohmann::json& summary);

// ---------------------------------------------------------------------------------------------
// Perception: randomized desks for training data and for the recognition study

/// How randomized desks are drawn: a random subset of the library on the desk at random poses, the
/// lighting's intensity and colour, the camera's pose, the desk top's colour and texture scale.
struct RandomDeskOptions {
  std::string scene = "desk_default";
  int min_objects = 3, max_objects = 12;
  bool vary_lighting = true;   // false: the named presets only (the recognition study's bright and dim)
  double camera_jitter_m = 0.02, camera_jitter_deg = 1.5;
  bool depth_noise = true;     // the structured-light camera's errors
};

/// `hitf dataset`: randomized desk frames with labels for training a detector.
struct DatasetOptions {
  RandomDeskOptions desk;
  int frames = 100;
  uint64_t seed = 1;
  std::vector<std::string> lighting;  // presets to draw around (empty: all of the scene's)
  std::filesystem::path out;
};

/// Renders the frames and writes, into options.out (staged; replaced whole): images/NNNNNN.png
/// (RGB), depth/NNNNNN.png (uint16 mm, the camera's errors included), labels/NNNNNN.txt (YOLO: class
/// cx cy w h, normalized), annotations.json (COCO: boxes, polygon masks, and color/shape/material
/// attributes per annotation), crops/ (the embedded CNN's inputs for every candidate segment,
/// labelled by ground truth or "background": crops.npy uint8 [N,6,64,64], crops.jsonl, vocab.json)
/// and dataset.json (seed, frames, options, classes). Returns dataset.json's content.
nlohmann::json WriteDataset(const DatasetOptions& options, const ProgressFn& progress = {});

/// `hitf perception-eval`: the recognition study (the paper's Tables 1-2) on randomized desks.
struct PerceptionEvalOptions {
  RandomDeskOptions desk;
  int frames = 100;                   // per lighting
  uint64_t seed = 1000003;            // far from any training seed: scenes never used in training
  std::vector<std::string> lighting = {"bright", "dim"};
  std::string perception = "embedded";
  std::filesystem::path perception_models;
  perception::OnnxModelFiles onnx_files;
  std::filesystem::path out;          // eval.json, summary.md, pr_curve.csv, confusion_*.csv (+ PNGs by tools/plot_perception)
};

/// Runs perception on every frame and scores it against ground truth: per-class precision and
/// recall at the operating point, the precision-recall curve, the confusion matrix, attribute
/// accuracy per attribute, position error and time per frame, per lighting. A detection matches
/// the object whose true footprint holds its position. Returns eval.json's content.
nlohmann::json EvaluatePerception(const PerceptionEvalOptions& options, const ProgressFn& progress = {});
/// The eval's tables as markdown.
std::string PerceptionEvalMarkdown(const nlohmann::json& eval);

// ---------------------------------------------------------------------------------------------
// Identity: synthetic faces, enrollment, training data for the embedded identifier, the study

/// Someone whose face the face camera sees: a profile's user or a synthetic identity.
struct FaceSubject {
  std::string user_id;
  std::string split;            // "train" | "dev" | "test" for synthetic identities; the profile's split otherwise
  sim::FaceAppearance face;
  std::string looks_like;       // a synthetic look-alike: the identity whose skin, hair and glasses it shares
  bool consent_biometric = true;
};

/// `count` synthetic identities of a split ("train": for training the embedder; "dev": for choosing
/// thresholds; "test": for reporting), drawn from disjoint seed ranges. Every fourth one looks like
/// the one before it (same skin, hair and glasses; its own features). Deterministic.
std::vector<FaceSubject> SyntheticIdentities(std::string_view split, int count);
/// The face subjects of user profiles.
std::vector<FaceSubject> FaceSubjectsOf(const std::map<std::string, UserProfile>& users);

/// The spread of enrollment frames: the person looks at the camera (small turns), no occluder, eyes open.
sim::FaceVariation EnrollmentVariation();

/// The face camera's frame (RGB, with the world's current face conditions) as the identifier takes it.
identity::FaceFrame FaceFrameOf(sim::World& world, sim::Renderer& renderer);

/// Renders `frames` enrollment frames of `face` in `world` (seating the user, then restoring the
/// seat and the face as they were) and embeds them; frames with no face found are skipped.
std::vector<std::vector<float>> EnrollmentEmbeddings(sim::World& world, sim::Renderer& renderer, identity::Identifier& identifier,
                                                     const sim::FaceAppearance& face, int frames, uint64_t seed);

/// `hitf enroll`: enrollment into a store.
struct EnrollOptions {
  std::filesystem::path db;
  std::string user;                 // the user id (a profile's user_id must agree when the profile names one)
  std::filesystem::path profile;    // the person: their face and their consent
  int frames = 10;
  std::string identity = "embedded";
  identity::IdentitySetup setup;    // the backend's model files
  uint64_t seed = 1;
};
/// What enrollment did.
struct EnrollResult {
  std::string user, model;
  bool consent_biometric = false;
  int frames = 0, faces_found = 0, templates_stored = 0, templates_total = 0;
};
/// Adds the user if absent, records the profile's consent and, only with biometric consent, stores
/// one template per frame whose face was found. Without consent nothing is rendered or stored
/// (and templates stored earlier are deleted, as withdrawing consent does).
EnrollResult Enroll(const EnrollOptions& options);

/// `hitf face-dataset`: face-camera frames of synthetic "train" identities for training the
/// embedded detector and embedder.
struct FaceDatasetOptions {
  int identities = 300;
  int frames_per_identity = 30;
  double empty_share = 0.08;          // frames with the seat empty (the detector's negatives)
  uint64_t seed = 7;
  sim::FaceVariation variation;
  std::filesystem::path out;
};
/// Writes into options.out (staged; replaced whole): detector/frames.npy (uint8 [N, 96, 128, 3],
/// the frame shrunk as the detector sees it), detector/targets.npy (float32 [N, 5]: presence and the
/// true face box's cx, cy, w, h over the frame's size), crops/crops.npy (uint8 [M, 64, 64, 3]:
/// FaceCrop around the true box, jittered as a detector errs), crops/labels.json (each crop's
/// identity index), samples/*.png (frames to look at) and dataset.json. Returns dataset.json's content.
nlohmann::json WriteFaceDataset(const FaceDatasetOptions& options, const ProgressFn& progress = {});

/// `hitf identity-eval`: enroll a gallery, probe with fresh frames, score frames and vote windows.
struct IdentityEvalOptions {
  std::vector<FaceSubject> subjects;  // every one is probed; those enrolled are the gallery (see EvaluateIdentity)
  int frames = 40;                    // probe frames per subject and lighting
  int enroll_frames = 10;
  int switch_frames = 30;             // frames after a change of user, for the switch delay
  std::vector<std::string> lighting = {"bright", "dim"};
  std::string identity = "embedded";
  identity::IdentitySetup setup;
  uint64_t seed = 5000011;            // probe frames never drawn in training
  std::filesystem::path out;          // eval.json, summary.md, roc.csv (+ roc.png by tools/plot_identity)
};
/// Enrolls the gallery in bright light (five subjects in eight: index % 4 != 1 and index % 8 != 7;
/// the others are impostors, and those at index % 8 == 7 look like a gallery member), then per
/// lighting probes each subject with `frames` frames through the vote. Per frame and per vote window:
/// FAR (an impostor's frames or windows naming an enrolled person, over the impostors'), FRR (a
/// gallery member's frames or windows not naming them, over theirs) and misidentification; the
/// switch delay (frames from a real change of user to the vote confirming the new one); the
/// verification ROC and EER; time per frame. Returns eval.json.
nlohmann::json EvaluateIdentity(const IdentityEvalOptions& options, const ProgressFn& progress = {});
/// The eval's tables as markdown.
std::string IdentityEvalMarkdown(const nlohmann::json& eval);

// ---------------------------------------------------------------------------------------------
// The arm study

/// `hitf arm-eval`: every chosen library object picked and placed at random reachable targets, on
/// a clear desk and among other objects, with the object poses from ground truth (this isolates
/// the arm from perception).
struct ArmEvalOptions {
  std::string scene = "desk_default";
  std::vector<std::string> objects;   // empty: the whole library
  int targets = 10;                   // targets per object and clutter level
  std::vector<int> clutter = {0, 10}; // other objects on the desk
  std::string executor = "arm";
  std::string planner = "RRTConnect";
  uint64_t seed = 1;
  std::filesystem::path out;          // eval.json, summary.md, trials.csv
};
/// Runs the trials: per object and clutter level one desk (the object and `clutter` others drawn
/// from the library by the seed, at seeded poses), then `targets` placements, each from the
/// object's starting pose with the arm at home, to a target drawn uniformly over the desk among
/// those that are free (footprint 1 cm clear of the others, inside the workspace margin) and
/// reachable top-down (the draws that were not are counted). Per clutter level: success, per
/// category and per grasp, every outcome's count, plan time, simulated and wall time (real-time
/// factor), final position and yaw error, and the largest force the arm or the moved object put
/// on another object. Returns eval.json (also written with summary.md and trials.csv when `out`
/// is set).
nlohmann::json EvaluateArm(const ArmEvalOptions& options, const ProgressFn& progress = {});
/// The study's tables as markdown.
std::string ArmEvalMarkdown(const nlohmann::json& eval);

// ---------------------------------------------------------------------------------------------
// The text benchmark: placement queries with their expected location, for any reasoner

/// One query of a text benchmark (tests/data/placement_benchmark.jsonl): a `hitf place` query,
/// the location the person would use, the kind of rule, the kind of name and the split.
struct TextBenchmarkCase {
  std::string id;         // "<scenario>.<n>"
  std::string split;      // "dev" | "test"
  std::string grouping;   // category, subcategory, color, shape, material, function, mixed, exception, ...
  std::string name_kind;  // common | multiword | unfamiliar
  std::string expected;   // one of the query's seen locations
  reasoning::PlacementQuery query;
};
/// Reads a text benchmark (JSONL); InputError naming the file, the line and the field for a
/// malformed line, a missing field, or an expected location no evidence object is at.
std::vector<TextBenchmarkCase> ReadTextBenchmark(const std::filesystem::path& path, const JsonLimits& limits = {});

/// A reasoner's accuracy on a text benchmark, per split and per row ("all", each grouping, and
/// "name: <kind>"), with the majority and random baselines (random: uniform over the seen
/// locations, its expected accuracy) beside it.
struct TextBenchmarkScore {
  struct Row {
    int n = 0, right = 0;
    double majority_right = 0, random_right = 0;  // expected right answers of the baselines
  };
  std::map<std::string, std::map<std::string, Row>> rows;  // split -> row -> tally
  std::map<std::string, int> scenarios;                    // split -> scenarios
  std::map<std::string, double> macro_pct;                 // split -> mean accuracy over the groupings
  std::vector<nlohmann::json> misses;                      // {id, split, object, decided, expected, rationale}
  nlohmann::json ToJson() const;
  /// One markdown table per split.
  std::string Markdown() const;
};
/// Asks `reasoner` every case (seeing what `config` allows) and scores the answers; a decision
/// that fails counts as wrong.
TextBenchmarkScore ScoreTextBenchmark(const std::vector<TextBenchmarkCase>& cases, reasoning::Reasoner& reasoner,
                                      reasoning::AblationConfig config);

}  // namespace hitf::harness
