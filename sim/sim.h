// hitf_sim: the MuJoCo adapter. Scene manifests and the object library (data), the World (model +
// state built from a manifest, a chosen object set and a seed; ground truth), and the offscreen
// Renderer (EGL / OSMesa / none) producing RGB-D + segmentation Frames with intrinsics and pose.
//
// This is the only module that includes MuJoCo headers; this header only forward-declares the
// MuJoCo types so that users of the module do not see them. Frames: world z up, metres; camera
// frames follow OpenCV (x right, y down, z forward). Threading: a World and a Renderer are used
// from one thread at a time; a Renderer's GL context is current on the thread that renders.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "common/common.h"
#include "geometry/geometry.h"

struct mjModel_;
struct mjData_;

namespace hitf::sim {

// the desk geometry lives in hitf_geometry; these names keep the simulator's code short
using geometry::CameraIntrinsics;
using geometry::CameraModel;
using geometry::Deproject;
using geometry::Desk;
using geometry::DeskRegion;
using geometry::Footprint;
using geometry::Project;

// ---------------------------------------------------------------------------------------------
// MuJoCo version

/// The MuJoCo library version string ("2.2.2").
std::string MujocoVersion();
/// Throws std::runtime_error if the MuJoCo headers this was built with differ from the library
/// loaded at run time (they must match exactly).
void CheckMujocoVersion();
/// Routes MuJoCo's warnings to stderr (instead of stdout and MUJOCO_LOG.TXT) and turns its fatal
/// errors into a one-line message and exit code 3 (instead of a "press Enter" prompt). Sets
/// process-wide MuJoCo hooks: call it from main() only.
void InstallMujocoMessageHandlers();

// ---------------------------------------------------------------------------------------------
// Vocabularies and the object library

using Rgb = std::array<float, 3>;

/// How a material renders and its friction against the desk (assets/vocab/materials.json).
struct MaterialLook {
  std::string name;
  float specular = 0.5f, shininess = 0.5f, reflectance = 0.f, alpha = 1.f;
  double friction = 0.8;
};

/// One primitive of an object, in the object frame (origin at the footprint centre on the desk,
/// z up, metres). `size` holds MuJoCo half-sizes; `color` is resolved to a colour name. Parts are
/// visual and carry the mass; contacts use one box proxy per object (its bounding box), which
/// keeps physics fast and grasps predictable.
struct ObjectPart {
  std::string geom_type;  // box | cylinder | capsule | sphere | ellipsoid
  std::array<double, 3> size{};
  std::array<double, 3> pos_m{};
  std::array<double, 3> euler_deg{};
  std::string color;     // a colour name from the vocabulary
  std::string material;  // a material name from the vocabulary
};

/// Ground truth of one library object: its attributes and its build.
struct ObjectInfo {
  std::string name, category, color, accent_color, shape, material, function;
  double mass_kg = 0;
  std::array<double, 3> size_m{};  // full extents of the object's box at rest (x, y, z)
  std::array<double, 3> bbox_center_m{};  // centre of that box in the object frame
  std::vector<ObjectPart> parts;
  /// Radius of the smallest circle about the object origin that holds its footprint, metres.
  double FootprintRadius() const;
  /// The footprint when the object's origin stands at `xy_m` with yaw `yaw_rad`.
  Footprint FootprintAt(const Eigen::Vector2d& xy_m, double yaw_rad) const;
  /// The attributes as key/value pairs (category, color, shape, material, function).
  std::map<std::string, std::string> Attributes() const;
};

/// The object library and its vocabularies, loaded from scenes/objects/library.json and
/// assets/vocab/{colors,materials}.json. Loading validates everything (unknown category, colour or
/// material; bad part) and throws InputError naming the file and field.
class ObjectLibrary {
 public:
  static ObjectLibrary Load(const std::filesystem::path& library_json,
                            const std::filesystem::path& vocab_dir);
  /// The shipped library under DataRoot().
  static ObjectLibrary LoadDefault();

  const std::vector<ObjectInfo>& objects() const { return objects_; }
  /// nullptr if there is no such object.
  const ObjectInfo* Find(std::string_view name) const;
  /// Throws InputError (listing close names) if there is no such object.
  const ObjectInfo& Get(std::string_view name) const;
  /// The `n` library names closest to `name` by edit distance (for "did you mean" hints).
  std::vector<std::string> ClosestNames(std::string_view name, size_t n) const;
  const std::map<std::string, Rgb>& colors() const { return colors_; }
  const std::map<std::string, MaterialLook>& materials() const { return materials_; }
  const std::filesystem::path& source() const { return source_; }

 private:
  std::vector<ObjectInfo> objects_;
  std::map<std::string, Rgb> colors_;
  std::map<std::string, MaterialLook> materials_;
  std::filesystem::path source_;
};

// ---------------------------------------------------------------------------------------------
// Scene manifests

/// A named lighting preset: scene lights scaled and tinted, headlight levels set.
struct LightingPreset {
  std::string name;
  double light_scale = 1.0;
  double headlight_ambient = 0.25, headlight_diffuse = 0.35;
  Rgb tint{1, 1, 1};
};

/// An object of a scene's default set; a missing pose is sampled from the seed.
struct ObjectPlacement {
  std::string name;
  std::optional<Eigen::Vector2d> xy_m;  // on the desk top, world frame
  std::optional<double> yaw_deg;
  bool parked = false;  // built off the desk, as ParkObject leaves it (for objects that appear later); xy_m must be empty
};

/// A scene: the MJCF it is built from plus the data the harness needs about it. Loaded from
/// scenes/NAME.json; paths inside are relative to the manifest's folder.
struct SceneManifest {
  std::string name, description;
  std::filesystem::path manifest_path, mjcf_path;
  Desk desk;
  std::map<std::string, std::array<int, 2>> camera_sizes;  // camera name -> width, height
  std::map<std::string, LightingPreset> lighting_presets;
  std::string default_lighting = "bright";
  std::array<double, 6> arm_home_deg{};
  double gripper_open_m = 0.04;
  Eigen::Vector3d user_seat_xyz_m = Eigen::Vector3d::Zero(), user_away_xyz_m = Eigen::Vector3d(3, 3, 0);
  std::vector<ObjectPlacement> objects;

  /// Reads and validates a manifest (unknown keys rejected). Throws InputError.
  static SceneManifest FromJsonFile(const std::filesystem::path& path);
  /// Resolves `--scene NAME|PATH`: a name of a shipped scene, a manifest .json path, or an MJCF
  /// .xml path (which then replaces desk_default's MJCF). Throws InputError listing the shipped
  /// scene names when nothing matches.
  static SceneManifest Resolve(std::string_view name_or_path);
  /// Names of the shipped scenes (scenes/*.json under DataRoot()).
  static std::vector<std::string> ShippedSceneNames();
  /// The JSON form (as written into result files).
  nlohmann::json ToJson() const;
};

// ---------------------------------------------------------------------------------------------
// Faces

/// How the seated user's face looks; painted into the face texture by World::SetFaceAppearance.
struct FaceAppearance {
  uint64_t seed = 0;  // small per-user variation of feature placement
  Rgb skin{0.87f, 0.72f, 0.60f};
  std::string hair = "short";  // short | long | bald
  Rgb hair_color{0.2f, 0.1f, 0.05f};
  bool glasses = false;
};

/// What may pass in front of the face in a frame.
enum class FaceOccluder { kNone, kHand, kCup };

/// How a face looks in one frame, on top of who it is: the head's pose, the expression, glasses
/// taken off, and a hand or a cup raised in front of the face.
struct FaceConditions {
  double yaw_deg = 0;    // head turn about world z (+: the face turns toward +x)
  double pitch_deg = 0;  // nod about world x (+: the face tilts up)
  double smile = 0;      // 0 neutral .. 1 broad smile
  double mouth_open = 0; // 0 closed .. 1 wide open
  bool eyes_closed = false;
  bool glasses_off = false;  // a user who wears glasses has taken them off (no effect otherwise)
  FaceOccluder occluder = FaceOccluder::kNone;
  double occlusion = 0;      // how far the occluder rises over the face: 0 chin, 0.5 nose, 1 brows
  double occluder_dx_m = 0;  // its sideways offset from the face's centre line
};

/// The spread SampleFaceConditions draws from (probabilities per frame).
struct FaceVariation {
  double max_yaw_deg = 30, max_pitch_deg = 15;
  double p_smile = 0.3, p_mouth_open = 0.15, p_blink = 0.08, p_glasses_off = 0.2;
  double p_occluded = 0.15, max_occlusion = 0.6;
};

/// Draws one frame's conditions (uniform pose within the limits; the rest by their probabilities).
FaceConditions SampleFaceConditions(std::mt19937_64& rng, const FaceVariation& variation = {});

/// A procedural identity: skin tone, hair style and colour, glasses, and the feature geometry (from
/// `seed`) drawn from fixed palettes. The same seed gives the same face.
FaceAppearance SyntheticFace(uint64_t seed);
/// A face that looks like `like` (same skin, hair and glasses) with its own features from `seed`.
FaceAppearance LookAlikeFace(const FaceAppearance& like, uint64_t seed);

/// Paints a face texture (RGB, 8-bit, square, row 0 at the top of the face) with the expression
/// and glasses of `conditions` (pose and occluders are the world's). Deterministic.
cv::Mat PaintFace(const FaceAppearance& face, int size_px, const FaceConditions& conditions = {});

// ---------------------------------------------------------------------------------------------
// The arm's data

/// A configuration (or velocity) of the arm's six joints, pan first: radians (rad/s).
using ArmJoints = Eigen::Matrix<double, 6, 1>;

/// A convex collision primitive, MuJoCo's conventions: `half_size_m` holds a box's half extents,
/// a sphere's radius (x), or a cylinder's or capsule's radius (x) and half-length (y) about the
/// shape's own z axis.
struct CollisionShape {
  enum class Type { kBox, kSphere, kCylinder, kCapsule };
  Type type = Type::kBox;
  Eigen::Vector3d half_size_m = Eigen::Vector3d::Zero();
  Eigen::Isometry3d pose_world = Eigen::Isometry3d::Identity();
  std::string name;  // the MuJoCo geom's name
};

/// What the MJCF says about the arm, read once when the world is built.
struct ArmDescription {
  ArmJoints lower_rad = ArmJoints::Zero(), upper_rad = ArmJoints::Zero();  // joint limits
  ArmJoints home_rad = ArmJoints::Zero();  // the manifest's home pose
  double gripper_max_gap_m = 0.1;          // fingers fully open
  double gripper_open_gap_m = 0.08;        // the manifest's open gap
  double gripper_max_force_n = 20;         // the finger servo's force limit
  double suction_force_n = 30;             // the vacuum's pull at full power
  double suction_reach_m = 0.008;          // how far the relaxed cup reaches past the fingertips
  double suction_travel_m = 0.08;          // how far the plunger can be pushed in
  Eigen::Isometry3d base_world = Eigen::Isometry3d::Identity();  // the robot's base frame in the world
};

/// One contact in the world: what touches what (names as in World::SegmentationLabels, "arm"
/// for every arm part) and the contact's normal force.
struct ContactReport {
  std::string a, b;
  double normal_force_n = 0;
  Eigen::Vector3d position_world_m = Eigen::Vector3d::Zero();  // where the contact is
};

// ---------------------------------------------------------------------------------------------
// The world

/// What to build: a manifest's objects (or a chosen subset/superset) at given or sampled poses.
struct WorldOptions {
  uint64_t seed = 0;
  /// Objects to place; empty means the manifest's default set. Fixed poses must keep the object's
  /// contact box wholly on the desk and clear of the other fixed ones; poses left empty are
  /// sampled from the seed with the boxes on the desk and at least 1 cm apart.
  std::vector<ObjectPlacement> objects;
  std::string lighting;        // empty: the manifest's default preset
  double settle_s = 0.3;       // physics time to let objects come to rest after building
  bool user_present = true;
};

/// Ground truth of one object.
struct ObjectState {
  std::string name;
  Eigen::Vector3d position_world_m = Eigen::Vector3d::Zero();  // body origin (footprint centre)
  Eigen::Quaterniond orientation_world = Eigen::Quaterniond::Identity();
  double yaw_rad = 0;
  std::optional<char> region;  // the desk region under the footprint's centre, if it is on the desk top
  bool on_desk = false;        // origin over the desk top, between 2 cm below its surface and
                               // the object's largest extent + 2 cm above (so stacked counts)
  bool upright = false;        // object z axis within 30 degrees of world z
};

/// A built scene: owns the MuJoCo model and data. Build fails with InputError on bad input
/// (unknown object, unplaceable layout, MJCF error with MuJoCo's message, missing named element).
/// Same manifest, options and seed give the same model and the same state after any number of
/// steps. Move-only.
class World {
 public:
  static World Build(const SceneManifest& manifest, const ObjectLibrary& library,
                     const WorldOptions& options = {});
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;
  ~World();

  /// Raw MuJoCo access for sim-level code and tests (never null).
  const mjModel_* model() const;
  mjData_* data();
  const mjData_* data() const;

  const SceneManifest& manifest() const;
  const ObjectLibrary& library() const;
  /// A number no other world built by this process has: a key for caches of what a world's model
  /// alone decides (an address may be reused once a world is gone).
  uint64_t serial() const;
  /// The generated MJCF the model was compiled from (for inspection and bug reports).
  const std::string& mjcf() const;
  uint64_t seed() const;

  /// Advances physics by `steps` timesteps. Returns false if MuJoCo reported a warning
  /// (instability, contact buffer full); the state is still valid.
  bool Step(int steps = 1);
  /// Like Step, but once every degree of freedom is at rest (each |qvel| below `rest_speed` and
  /// |qacc| below `rest_accel`, after a real step), the remaining steps only advance the clock:
  /// a resting world stepped on would stay where it is. The first step is always taken, so a
  /// teleport or a new control target is simulated. Returns false on a MuJoCo warning.
  bool StepUnlessAtRest(int steps, double rest_speed = 1e-3, double rest_accel = 1e-2);
  /// Increments whenever what the cameras could see may have changed: every Set*/Park* call and
  /// every Step that starts or ends with something moving (raw writes through data() do not count).
  uint64_t revision() const;
  /// True when every degree of freedom rests (each |qvel| below `rest_speed`, |qacc| below `rest_accel`).
  bool AtRest(double rest_speed = 1e-3, double rest_accel = 1e-2) const;
  double time_s() const;
  double timestep_s() const;

  /// Names of the objects in the scene, in build order.
  std::vector<std::string> ObjectNames() const;
  /// Ground truth of every object / of one (throws InputError for an unknown name).
  std::vector<ObjectState> ObjectStates() const;
  ObjectState ObjectStateOf(std::string_view name) const;
  /// Teleports an object to (x, y) on the desk top with a yaw, at rest.
  void SetObjectPose(std::string_view name, const Eigen::Vector2d& xy_m, double yaw_rad);
  /// The ground-truth footprint of every object on the desk except `except`, with its name.
  std::vector<std::pair<std::string, Footprint>> FootprintsOnDesk(std::string_view except = {}) const;
  /// Takes an object off the desk to its own storage spot on the floor, far outside every
  /// camera's view, at rest (for objects that are added or removed during an episode).
  void ParkObject(std::string_view name);

  /// Switches the lighting preset (takes effect on the next rendered frame). Throws InputError
  /// naming the valid presets.
  void SetLighting(std::string_view preset);
  const LightingPreset& lighting() const;
  /// Sets a lighting that need not be one of the manifest's presets (for randomized renders).
  void SetLighting(const LightingPreset& lighting);

  /// Moves a camera away from the scene's pose by `offset_m` (metres) and `rotation_rad` (an
  /// axis-angle vector), both in the camera's own OpenCV frame; replaces any earlier offset (zero
  /// restores the scene's pose). For camera jitter in randomized renders. InputError for an unknown camera.
  void SetCameraOffset(std::string_view camera, const Eigen::Vector3d& offset_m, const Eigen::Vector3d& rotation_rad);
  /// Changes how the desk top looks: its material's colour multiplied by `tint` and its texture
  /// repeated `texture_repeat` times as often as built ({1,1,1} and 1: as built).
  void SetDeskLook(const Rgb& tint, double texture_repeat = 1.0);

  /// Puts the user in the seat or takes them away (out of every camera's view).
  void SetUserPresent(bool present);
  bool user_present() const;
  /// Repaints the face texture and recolours the head's skin and hair; renderers upload it before
  /// their next frame. Resets the face conditions to neutral.
  void SetFaceAppearance(const FaceAppearance& face);
  /// Poses the seated user's head, repaints the expression and raises or lowers the hand and cup
  /// in front of the face. These change only what the face camera sees (the desk camera's view of
  /// the desk is untouched), so revision() does not move; face_texture_revision() does when the
  /// texture changes. The occluders stay away while the seat is empty.
  void SetFaceConditions(const FaceConditions& conditions);
  const FaceConditions& face_conditions() const;
  /// The face last painted by SetFaceAppearance.
  const FaceAppearance& face_appearance() const;
  /// Ground truth for training and scoring face detectors: the image box (u0, v0, u1, v1, pixels)
  /// of the face's outline in `camera`, clipped to the image; std::nullopt when the seat is empty or
  /// the face is not in front of the camera. InputError for an unknown camera.
  std::optional<std::array<double, 4>> FaceBoxPx(std::string_view camera) const;
  /// Increments whenever the face texture changes (renderers compare it to re-upload).
  uint64_t face_texture_revision() const;

  /// The intrinsics and current pose of a named camera (throws InputError naming valid cameras).
  CameraModel Camera(std::string_view name) const;
  std::vector<std::string> CameraNames() const;

  /// Segmentation labels: index 0 is "background"; then "floor", "desk", "arm", "user",
  /// "room", then each object's name. Stable for the lifetime of the World.
  const std::vector<std::string>& SegmentationLabels() const;
  /// The label index of a MuJoCo geom id (0 when unlabelled).
  int LabelOfGeom(int geom_id) const;

  // --- the arm. Its joints follow position servos with gravity and damping feedforward (applied
  // at every step, as a robot's joint controller does); the fingers are one coupled servo; the
  // suction cup's vacuum is an adhesion actuator.

  /// Limits, home pose, gripper and base frame, as the MJCF gives them.
  const ArmDescription& arm() const;
  /// The joint encoders: positions (rad) and velocities (rad/s).
  ArmJoints ArmJointPositions() const;
  ArmJoints ArmJointVelocities() const;
  /// Sets the joint servos' targets (clamped to the limits), with the velocity the trajectory has
  /// there (for the damping feedforward). Takes effect at the next Step.
  void SetArmTargets(const ArmJoints& q_rad, const ArmJoints& qd_rad_s = ArmJoints::Zero());
  const ArmJoints& arm_targets() const;
  /// Puts the arm at `q_rad` at rest with the servos holding it there (resets, tests).
  void SetArmPose(const ArmJoints& q_rad);
  /// Drives the fingers toward a pad gap (metres, clamped to 0 .. gripper_max_gap_m) with at most
  /// `max_force_n` (clamped to the servo's limit).
  void SetGripperTarget(double gap_m, double max_force_n);
  /// The gap between the finger pads now (metres).
  double GripperGap() const;
  /// Switches the suction cup's vacuum on or off.
  void SetSuction(bool on);
  bool suction_on() const;
  /// How far the suction cup's plunger is pushed in (metres; 0 relaxed).
  double SuctionCompression() const;
  /// True when the cup touches something (a vacuum sensor reads a seal).
  bool SuctionSealed() const;
  /// Every active contact with a normal force above `min_force_n`.
  std::vector<ContactReport> Contacts(double min_force_n = 0) const;

 private:
  struct State;
  explicit World(std::unique_ptr<State> state);
  /// Writes the arm servos' feedforward controls for the current state (between mj_step1 and 2).
  void ApplyArmServos();
  /// One physics step with the servos applied.
  void StepOnce();
  /// The index of a named object; InputError for an unknown name.
  size_t IndexOf(std::string_view name) const;
  /// Moves the head and the occluders to the current face conditions.
  void PoseFace();
  /// Paints the current face with the current expression into the model's texture.
  void PaintFaceTexture();
  /// Puts object `i`'s free body at rest at `position_m` with a yaw about world z.
  void SetAtRest(size_t i, const Eigen::Vector3d& position_m, double yaw_rad);
  std::unique_ptr<State> state_;
  friend class Renderer;
  friend class ArmKinematics;
};

// ---------------------------------------------------------------------------------------------
// Arm kinematics

/// Forward kinematics, Jacobians and collision shapes of a world's arm at any configuration,
/// computed on a private copy of the model's state: the world itself is never touched. The world
/// must outlive this object; one thread at a time.
class ArmKinematics {
 public:
  explicit ArmKinematics(const World& world);
  ~ArmKinematics();
  ArmKinematics(ArmKinematics&&) noexcept;
  ArmKinematics& operator=(ArmKinematics&&) noexcept;

  const ArmDescription& arm() const;
  /// The tool frame (the fingertips' centre, world frame) at `q`: z along the fingers (out of the
  /// palm), x the direction the fingers close along.
  Eigen::Isometry3d ToolPose(const ArmJoints& q) const;
  /// The tool frame's Jacobian at `q`: rows 0..2 the tool point's linear velocity, rows 3..5 the
  /// angular velocity (world frame), per unit joint velocity.
  Eigen::Matrix<double, 6, 6> ToolJacobian(const ArmJoints& q) const;
  /// The calibration marker's centre (world frame) at `q`, and its radius.
  Eigen::Vector3d MarkerPosition(const ArmJoints& q) const;
  double marker_radius_m() const;
  /// The collision primitives of the arm's links, fingers (`gripper_gap_m` apart) and relaxed
  /// suction cup at `q`, world frame.
  std::vector<CollisionShape> LinkShapes(const ArmJoints& q, double gripper_gap_m) const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// ---------------------------------------------------------------------------------------------
// Rendering

/// GL backends. kAuto tries EGL (GPU device, then Mesa surfaceless), then OSMesa, then none.
enum class GlBackend { kAuto, kEgl, kOsmesa, kNone };
/// "auto" | "egl" | "osmesa" | "none"; throws InputError for anything else.
GlBackend ParseGlBackend(std::string_view name);
std::string_view GlBackendName(GlBackend backend);
/// The backend named by $HITF_GL, or `fallback` when it is unset.
GlBackend GlBackendFromEnvironment(GlBackend fallback = GlBackend::kAuto);

/// What to read back for a frame.
struct RenderRequest {
  bool rgb = true;
  bool depth = true;
  bool segmentation = false;
};

/// One camera frame. Images are row 0 at the top; empty when not requested (or backend none).
struct Frame {
  CameraModel camera;
  double sim_time_s = 0;
  cv::Mat rgb;      // CV_8UC3, RGB channel order
  cv::Mat depth_m;  // CV_32FC1, metres along the optical axis; 0 where nothing was hit
  cv::Mat labels;   // CV_32SC1, index into World::SegmentationLabels()
};

/// An offscreen renderer bound to one World's model. Backend none renders nothing (frames carry
/// only the camera model). A process uses one GL library: after EGL has been chosen, OSMesa
/// cannot be (and vice versa); Create throws std::runtime_error then, and when a requested
/// backend cannot start.
class Renderer {
 public:
  static std::unique_ptr<Renderer> Create(const World& world, GlBackend requested);
  /// A renderer for `world` that keeps `previous`'s GL context, and with it the driver's compiled
  /// shaders: much cheaper than Create for the next episode of a worker (a fresh llvmpipe context
  /// costs 0.2 - 0.5 s before its first frame). Falls back to Create when the offscreen size
  /// differs or `previous` has no GL context. `previous` is consumed.
  static std::unique_ptr<Renderer> Rebind(std::unique_ptr<Renderer> previous, const World& world);
  ~Renderer();

  GlBackend backend() const;
  /// e.g. "egl (surfaceless): llvmpipe (LLVM 15.0.6, 256 bits)".
  const std::string& description() const;
  /// Renders `camera` of `world` (which must be the World this renderer was created for).
  Frame Render(const World& world, std::string_view camera, const RenderRequest& request = {});

 private:
  struct State;
  explicit Renderer(std::unique_ptr<State> state);
  // the model's scene and mjrContext on the state's (current) GL context, offscreen buffer selected
  static void BindModel(State& state, const mjModel_* model);
  std::unique_ptr<State> state_;
};

/// An MP4 (MPEG-4 part 2, through OpenCV's VideoWriter) of one camera of a world: one frame per
/// Frame call, with optional lines of text over a dark band at the top (an overlay). The frames go
/// into a hidden file beside `path`, renamed onto it when the recorder is destroyed, so a link at
/// `path` is never followed (one is refused) and a reader never sees half a video. Throws
/// InputError when `path` is a link or a folder or its folder is missing or not writable (checked
/// before OpenCV is asked, which then says nothing), std::runtime_error when the file cannot be
/// opened or the renderer has no GL context. The renderer must outlive the recorder; one thread at
/// a time.
class VideoRecorder {
 public:
  VideoRecorder(const std::filesystem::path& path, Renderer& renderer, const World& world, std::string camera, double fps);
  ~VideoRecorder();
  VideoRecorder(const VideoRecorder&) = delete;
  VideoRecorder& operator=(const VideoRecorder&) = delete;
  /// Renders the camera now and appends the frame, with `overlay` (one string per line) on it.
  void Frame(const World& world, const std::vector<std::string>& overlay = {});
  int frames() const { return frames_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  struct Writer;
  Renderer& renderer_;
  std::string camera_;
  std::filesystem::path path_, partial_;
  std::unique_ptr<Writer> writer_;
  int frames_ = 0;
};

/// A structured-light depth camera's errors, applied to a rendered frame's depth. Axial noise grows
/// with distance as sigma(z) = base + quad * (z - offset)^2 (the Kinect model of Nguyen, Izadi and
/// Lovell, 2012: about 2 mm at the desk camera's 1.1 m); pixels next to a depth jump drop out
/// (no return, as the projector's pattern breaks at edges); glass and shiny metal return weakly
/// or not at all. All parameters are plain data with the defaults in place.
struct DepthNoiseOptions {
  bool enabled = true;
  double sigma_base_m = 0.0012, sigma_quad_per_m = 0.0019, sigma_offset_m = 0.4;
  double edge_jump_m = 0.015;   // a neighbour this much nearer or farther makes an edge pixel
  double edge_dropout = 0.5;    // probability that an edge pixel has no return
  double glass_dropout = 0.6;   // probability of no return on glass ...
  double metal_dropout = 0.25;  // ... and on metal
  double glass_noise_scale = 3.0, metal_noise_scale = 2.0;  // axial noise multipliers where they do return
};

/// Applies DepthNoiseOptions to frames, with its own random stream (the same seed and the same
/// frames give the same noise). Needs the frame's segmentation labels (to know glass and metal);
/// frames without depth are left as they are.
class DepthNoise {
 public:
  DepthNoise(DepthNoiseOptions options, uint64_t seed);
  const DepthNoiseOptions& options() const { return options_; }
  /// Adds the noise to `frame.depth_m` in place (`world` gives each label's material).
  /// std::invalid_argument if the frame has depth but no labels.
  void Apply(const World& world, Frame& frame);

 private:
  DepthNoiseOptions options_;
  uint64_t seed_;
  uint64_t frames_ = 0;
};

/// Writes a frame as rgb.png, depth.png (uint16 millimetres), depth.npy (float32 metres),
/// seg.png (colourised), seg.json (label id -> name) and camera.json (K, T_world_cam, size,
/// clipping planes) into `dir` (created if needed). Files for parts the frame lacks are skipped.
/// Throws std::runtime_error if a file cannot be written.
void WriteFrameFiles(const Frame& frame, const std::vector<std::string>& labels,
                     const std::filesystem::path& dir);

/// Writes `text` to `path`, throwing std::runtime_error (naming the path) if any byte fails.
void WriteTextFile(const std::filesystem::path& path, const std::string& text);

/// Writes a float32 matrix as a NumPy .npy file (C order).
void WriteNpy(const cv::Mat& mat_32f, const std::filesystem::path& path);

}  // namespace hitf::sim
