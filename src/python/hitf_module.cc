// hitf._hitf: the Python module, built from the same C++ as the hitf command. Worlds (build, step,
// render to numpy), reasoners (any backend, or a Python callable as the policy), and the ablation.
// The pure-Python helpers (read_results) are in hitf/__init__.py beside it.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstring>
#include <iostream>

#include "common/common.h"
#include "harness/compare.h"
#include "harness/protocols.h"
#include "harness/experiment.h"
#include "harness/experiment_spec.h"
#include "harness/progress.h"
#include "reasoning/reasoning.h"
#include "sim/sim.h"

namespace py = pybind11;

namespace hitf::python {
namespace {

/// Thrown through the C++ harness when the user interrupts a Python policy (Ctrl-C): not a
/// std::exception, so no backend takes it for a failed answer; it reaches Python as KeyboardInterrupt.
struct Interrupted {};

py::object ToPython(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null: return py::none();
    case nlohmann::json::value_t::boolean: return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer: return py::int_(j.get<int64_t>());
    case nlohmann::json::value_t::number_unsigned: return py::int_(j.get<uint64_t>());
    case nlohmann::json::value_t::number_float: return py::float_(j.get<double>());
    case nlohmann::json::value_t::string: return py::str(j.get_ref<const std::string&>());
    case nlohmann::json::value_t::array: {
      py::list list;
      for (const auto& v : j) list.append(ToPython(v));
      return list;
    }
    case nlohmann::json::value_t::object: {
      py::dict dict;
      for (const auto& [k, v] : j.items()) dict[py::str(k)] = ToPython(v);
      return dict;
    }
    default: return py::none();
  }
}

nlohmann::json FromPython(py::handle o, int depth = 0) {
  if (depth > kMaxJsonDepth) throw std::invalid_argument("nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
  if (o.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(o)) return o.cast<bool>();
  if (py::isinstance<py::int_>(o)) return o.cast<int64_t>();
  if (py::isinstance<py::float_>(o)) return o.cast<double>();
  if (py::isinstance<py::str>(o)) return o.cast<std::string>();
  if (py::isinstance<py::dict>(o)) {
    nlohmann::json j = nlohmann::json::object();
    for (auto [k, v] : o.cast<py::dict>()) {
      if (!py::isinstance<py::str>(k)) throw std::invalid_argument("a dict key is not a string: " + py::repr(k).cast<std::string>());
      j[k.cast<std::string>()] = FromPython(v, depth + 1);
    }
    return j;
  }
  if (py::isinstance<py::list>(o) || py::isinstance<py::tuple>(o)) {
    nlohmann::json j = nlohmann::json::array();
    for (auto v : o) j.push_back(FromPython(v, depth + 1));
    return j;
  }
  throw std::invalid_argument("not a JSON value: " + py::repr(o).cast<std::string>());
}

/// A Python callable that C++ may copy and drop without the GIL: the reference is taken and
/// released under it.
using HeldFunction = std::shared_ptr<py::function>;
HeldFunction Hold(const py::function& f) {
  py::gil_scoped_acquire gil;
  return HeldFunction(new py::function(f), [](py::function* p) {
    py::gil_scoped_acquire gil;
    delete p;
  });
}

/// A reasoner over a Python callable: query dict in, answer dict out, under the GIL.
std::unique_ptr<reasoning::Reasoner> CallableReasoner(HeldFunction policy, bool fallback) {
  auto call = [policy](const nlohmann::json& query) -> nlohmann::json {
    py::gil_scoped_acquire gil;
    try {
      return FromPython((*policy)(ToPython(query)));
    } catch (py::error_already_set& e) {
      if (e.matches(PyExc_KeyboardInterrupt)) throw Interrupted{};
      throw std::runtime_error(e.what());
    }
  };
  return reasoning::MakeCallableReasoner("python", std::move(call), fallback);
}

/// The reasoner options from keyword arguments: a reasoner config dict (the --reasoner-config
/// JSON), then the backend and the exec command over it.
reasoning::ReasonerOptions ReasonerOptionsOf(const py::object& config, const std::optional<std::string>& backend,
                                             const std::optional<std::string>& policy_cmd, const std::optional<double>& policy_timeout) {
  reasoning::ReasonerOptions o;
  if (!config.is_none()) o = reasoning::ReasonerOptions::FromJson(FromPython(config), "reasoner");
  if (policy_cmd) {
    o.policy.command = *policy_cmd;
    o.backend = "exec";
  }
  if (backend) o.backend = *backend;
  if (policy_timeout) o.policy.timeout_s = *policy_timeout;
  return o;
}

/// A scene built into a MuJoCo world, with an offscreen renderer made at the first render.
class PyWorld {
 public:
  PyWorld(const std::string& scene, uint64_t seed, const std::string& lighting, bool user_present, const std::string& gl)
      : library_(sim::ObjectLibrary::LoadDefault()),
        world_(Build(scene, library_, seed, lighting, user_present)),
        gl_(sim::ParseGlBackend(gl)) {}

  double time() const { return world_.time_s(); }
  double timestep() const { return world_.timestep_s(); }
  void Step(int steps) {
    if (steps < 0) throw std::invalid_argument("steps must not be negative");
    py::gil_scoped_release release;
    world_.Step(steps);
  }
  /// Steps for `seconds` of simulated time.
  void Advance(double seconds) { Step(int(seconds / world_.timestep_s() + 0.5)); }
  bool AtRest() const { return world_.AtRest(); }
  std::vector<std::string> ObjectNames() const { return world_.ObjectNames(); }
  std::vector<std::string> CameraNames() const { return world_.CameraNames(); }

  py::list Objects() const {
    py::list out;
    for (const auto& s : world_.ObjectStates()) {
      py::dict d;
      d["name"] = s.name;
      d["position_m"] = py::make_tuple(s.position_world_m.x(), s.position_world_m.y(), s.position_world_m.z());
      d["yaw_rad"] = s.yaw_rad;
      d["region"] = s.region ? py::object(py::str(std::string(1, *s.region))) : py::object(py::none());
      d["on_desk"] = s.on_desk;
      d["upright"] = s.upright;
      out.append(d);
    }
    return out;
  }
  void SetObjectPose(const std::string& name, double x_m, double y_m, double yaw_rad) { world_.SetObjectPose(name, {x_m, y_m}, yaw_rad); }
  void SetLighting(const std::string& preset) { world_.SetLighting(preset); }

  py::dict Render(const std::string& camera, bool rgb, bool depth, bool segmentation) {
    sim::Frame frame;
    {
      py::gil_scoped_release release;
      if (!renderer_) renderer_ = sim::Renderer::Create(world_, gl_);
      frame = renderer_->Render(world_, camera, {rgb, depth, segmentation});
    }
    py::dict d;
    d["camera"] = frame.camera.name;
    d["sim_time_s"] = frame.sim_time_s;
    const auto& k = frame.camera.intrinsics;
    py::array_t<double> K({3, 3});
    const Eigen::Matrix3d m = k.K();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) K.mutable_at(r, c) = m(r, c);
    d["K"] = K;
    py::array_t<double> T({4, 4});
    const Eigen::Matrix4d t = frame.camera.T_world_cam.matrix();
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) T.mutable_at(r, c) = t(r, c);
    d["T_world_cam"] = T;
    d["rgb"] = ArrayOf<uint8_t>(frame.rgb, 3);
    d["depth_m"] = ArrayOf<float>(frame.depth_m, 1);
    d["labels"] = ArrayOf<int32_t>(frame.labels, 1);
    d["label_names"] = world_.SegmentationLabels();
    return d;
  }
  std::string renderer_description() const { return renderer_ ? renderer_->description() : "not started (the first render starts it)"; }

 private:
  static sim::World Build(const std::string& scene, const sim::ObjectLibrary& library, uint64_t seed, const std::string& lighting,
                          bool user_present) {
    sim::WorldOptions o;
    o.seed = seed;
    o.lighting = lighting;
    o.user_present = user_present;
    return sim::World::Build(sim::SceneManifest::Resolve(scene), library, o);
  }
  /// A copy of an image as a numpy array (H x W, or H x W x channels); None when not rendered.
  template <typename T>
  static py::object ArrayOf(const cv::Mat& image, int channels) {
    if (image.empty()) return py::none();
    std::vector<py::ssize_t> shape = {image.rows, image.cols};
    if (channels > 1) shape.push_back(channels);
    py::array_t<T> a(shape);
    const size_t row_bytes = size_t(image.cols) * channels * sizeof(T);
    auto* out = reinterpret_cast<unsigned char*>(a.mutable_data());
    for (int r = 0; r < image.rows; ++r) std::memcpy(out + size_t(r) * row_bytes, image.ptr(r), row_bytes);
    return a;
  }

  sim::ObjectLibrary library_;
  sim::World world_;
  sim::GlBackend gl_;
  std::unique_ptr<sim::Renderer> renderer_;
};

/// A placement reasoner: any backend of the factory table, or a Python callable.
class PyReasoner {
 public:
  PyReasoner(const std::optional<std::string>& backend, const py::object& policy, const py::object& config,
             const std::optional<std::string>& policy_cmd, const std::optional<double>& policy_timeout, bool fallback) {
    if (!policy.is_none()) {
      if (!py::isinstance<py::function>(policy)) throw std::invalid_argument("policy must be a callable: query dict -> answer dict");
      reasoner_ = CallableReasoner(Hold(policy.cast<py::function>()), fallback);
    } else {
      auto o = ReasonerOptionsOf(config, backend, policy_cmd, policy_timeout);
      o.fallback_to_embedded = fallback;
      reasoner_ = reasoning::MakeReasoner(o);
    }
  }
  std::string name() const { return std::string(reasoner_->name()); }
  py::object Decide(const py::dict& query, const std::string& config) {
    const auto q = reasoning::PlacementQueryFromJson(FromPython(query), "query");
    const auto c = reasoning::ParseAblationConfig(config);
    reasoning::PlacementDecision d;
    {
      py::gil_scoped_release release;  // a Python policy takes the GIL back for its call
      d = reasoner_->Decide(q, c);
    }
    return ToPython(reasoning::PlacementDecisionToJson(d));
  }

 private:
  std::unique_ptr<reasoning::Reasoner> reasoner_;
};

// the experiment: `spec` (a run.json or spec dict) or the defaults, then every keyword argument
// through the experiment spec's table (a keyword is a command-line option with '_' for '-'; a flag
// whose default is true is given as keyword=False)
harness::AblationOptions ExperimentOf(const std::string& out, const py::object& spec, bool policy_given, const py::kwargs& params) {
  harness::AblationOptions o;
  if (!spec.is_none()) {
    nlohmann::json recorded = FromPython(spec);
    nlohmann::json& config = recorded.contains("config") && recorded.contains("tool") ? recorded["config"] : recorded;
    // a run whose policy was a Python callable records backend "python": the callable given now replaces it
    if (policy_given && config.contains("reasoner") && config["reasoner"].value("backend", "") == "python") config["reasoner"]["backend"] = "embedded";
    o = harness::ExperimentSpecFromJson(recorded, "spec");
  }
  for (const auto& [key, value] : params) {
    const std::string name = py::str(key);
    if (value.is_none()) continue;  // None: the default (or the spec's)
    const auto* p = harness::FindExperimentParam(name);
    if (!p) {
      std::vector<std::string> valid;
      for (const auto& q : harness::ExperimentParams()) {
        if (!q.flag.empty()) valid.push_back(hitf::Replace(q.flag, '-', '_'));
      }
      throw InputError("run_ablation", name, "unknown keyword argument (valid: " + JoinNames(valid) + ")");
    }
    SetParam(*p, o, FromPython(py::reinterpret_borrow<py::object>(value)), "run_ablation", name);
  }
  o.out = out;
  harness::CheckExperimentSpec(o, "run_ablation");
  return o;
}

py::object RunAblation(const std::string& out, const py::object& policy, bool progress, const std::string& shard, const py::object& spec,
                       const std::optional<std::string>& backend, const py::object& reasoner_config,
                       const std::optional<std::string>& policy_cmd, const std::optional<double>& policy_timeout, const py::kwargs& params) {
  harness::AblationOptions o = ExperimentOf(out, spec, !policy.is_none(), params);
  o.shard = harness::ParseShard(shard, "shard");
  if (backend || !reasoner_config.is_none() || policy_cmd || policy_timeout) {
    o.reasoner = ReasonerOptionsOf(reasoner_config, backend, policy_cmd, policy_timeout);
  }
  if (!policy.is_none()) {
    if (!py::isinstance<py::function>(policy)) throw std::invalid_argument("policy must be a callable: query dict -> answer dict");
    const HeldFunction fn = Hold(policy.cast<py::function>());
    const bool fallback = o.reasoner.fallback_to_embedded;
    o.reasoner.backend = "python";  // what run.json records
    o.make_policy = [fn, fallback] { return CallableReasoner(fn, fallback); };
  }
  harness::ExperimentHooks hooks;
  if (progress) {
    hooks.after_run = [](const harness::GridRunInfo&, const harness::EpisodeResult&, const harness::AblationProgress& p) {
      std::cerr << "[" << p.runs_done << "/" << p.runs_total << "] " << p.decisions << " decisions, " << p.last << "\n";
    };
  }
  nlohmann::json summary;
  {
    py::gil_scoped_release release;
    summary = harness::RunAblation(o, hooks).ToJson();
  }
  return ToPython(summary);
}

}  // namespace
}  // namespace hitf::python

PYBIND11_MODULE(_hitf, m) {
  using namespace hitf::python;
  namespace sim = hitf::sim;
  m.doc() = "HITF-Sim: desk scenes in MuJoCo, placement reasoners and the S1/S2/S3 ablation, from Python.";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const hitf::InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const Interrupted&) {
      PyErr_SetNone(PyExc_KeyboardInterrupt);
    }
  });
  m.attr("__version__") = std::string(hitf::ToolVersion());
  m.def("scene_names", &sim::SceneManifest::ShippedSceneNames, "The shipped scene names (scenes/*.json).");
  m.def("backend_names", &hitf::reasoning::ReasonerBackendNames, "The reasoner backends, default first.");

  py::class_<PyWorld>(m, "World", "A desk scene built into a MuJoCo world; renders offscreen (EGL, OSMesa or none).")
      .def(py::init<const std::string&, uint64_t, const std::string&, bool, const std::string&>(), py::arg("scene") = "desk_default",
           py::arg("seed") = 0, py::arg("lighting") = "", py::arg("user_present") = true, py::arg("gl") = "auto",
           "Builds a shipped scene by name (or a manifest path), objects laid out from `seed`.")
      .def_property_readonly("time", &PyWorld::time, "Simulated time in seconds.")
      .def_property_readonly("timestep", &PyWorld::timestep, "The physics step in seconds.")
      .def("step", &PyWorld::Step, py::arg("steps") = 1, "Advances the physics by `steps` steps.")
      .def("advance", &PyWorld::Advance, py::arg("seconds"), "Advances the physics by `seconds` of simulated time.")
      .def("at_rest", &PyWorld::AtRest, "Whether every object is at rest.")
      .def("object_names", &PyWorld::ObjectNames)
      .def("camera_names", &PyWorld::CameraNames)
      .def("objects", &PyWorld::Objects, "Ground truth: each object's name, position_m, yaw_rad, region, on_desk, upright.")
      .def("set_object_pose", &PyWorld::SetObjectPose, py::arg("name"), py::arg("x_m"), py::arg("y_m"), py::arg("yaw_rad") = 0.0,
           "Puts an object on the desk at (x, y) in world metres.")
      .def("set_lighting", &PyWorld::SetLighting, py::arg("preset"))
      .def("render", &PyWorld::Render, py::arg("camera") = "desk_rgbd", py::arg("rgb") = true, py::arg("depth") = true,
           py::arg("segmentation") = false,
           "A frame as a dict: rgb (H x W x 3 uint8), depth_m (H x W float32, 0 = no hit), labels (H x W int32 into "
           "label_names, with segmentation=True), K (3 x 3), T_world_cam (4 x 4), sim_time_s.")
      .def_property_readonly("renderer", &PyWorld::renderer_description);

  py::class_<PyReasoner>(m, "Reasoner", "A placement policy: a backend of hitf (embedded, openai, replay, exec, ...) or a Python callable.")
      .def(py::init<const std::optional<std::string>&, const py::object&, const py::object&, const std::optional<std::string>&,
                    const std::optional<double>&, bool>(),
           py::arg("backend") = py::none(), py::arg("policy") = py::none(), py::arg("config") = py::none(), py::arg("policy_cmd") = py::none(),
           py::arg("policy_timeout") = py::none(), py::arg("fallback") = true,
           "backend: a name of backend_names(); policy: a callable query dict -> answer dict instead; config: a reasoner config "
           "dict (the --reasoner-config JSON); policy_cmd: the exec backend's command.")
      .def_property_readonly("name", &PyReasoner::name)
      .def("decide", &PyReasoner::Decide, py::arg("query"), py::arg("config") = "S3",
           "Decides where query['query'] goes (the hitf place query and answer, as dicts), seeing what `config` allows.");

  m.def("run_ablation", &RunAblation, py::arg("out"), py::kw_only(), py::arg("policy") = py::none(), py::arg("progress") = false,
        py::arg("shard") = "1/1", py::arg("spec") = py::none(), py::arg("backend") = py::none(), py::arg("reasoner_config") = py::none(),
        py::arg("policy_cmd") = py::none(), py::arg("policy_timeout") = py::none(),
        "Runs the ablation as `hitf ablation` does and returns the summary dict; the results folder `out` gets run.json, "
        "decisions.csv/.jsonl, summary.json and summary.md. policy: a callable query dict -> answer dict as the policy "
        "under test (else the backend, default embedded). shard: 'K/N' runs the K-th of N slices of the grid (see merge). "
        "spec: a recorded experiment (a run.json dict or a spec dict). Every other keyword is an experiment parameter, named "
        "as hitf ablation's option with '_' for '-' (protocol, configs, users, seeds, trials, quick, perception, identity, "
        "identity_reference, executor, ...; see `hitf ablation --help`).");
  m.def(
      "merge",
      [](const std::vector<std::string>& folders, const std::string& out) {
        nlohmann::json summary;
        {
          py::gil_scoped_release release;
          summary = hitf::harness::MergeAblation(std::vector<std::filesystem::path>(folders.begin(), folders.end()), out).ToJson();
        }
        return ToPython(summary);
      },
      py::arg("folders"), py::arg("out"),
      "Combines the results folders of shards of one grid (run_ablation(shard='K/N')) into `out`, as hitf merge does; "
      "returns the summary.");
  m.def(
      "compare",
      [](const std::string& a, const std::string& b, double detect_pct, double alpha, double power) {
        nlohmann::json comparison;
        {
          py::gil_scoped_release release;
          hitf::harness::CompareOptions options;
          options.detect_pct = detect_pct, options.alpha = alpha, options.power = power;
          comparison = hitf::harness::CompareResults(a, b, options).ToJson();
        }
        return ToPython(comparison);
      },
      py::arg("a"), py::arg("b"), py::kw_only(), py::arg("detect_pct") = 3.0, py::arg("alpha") = 0.05, py::arg("power") = 0.8,
      "Compares results folder b with a (b - a) as hitf compare does and returns compare.json's dict: per config, split and "
      "measure the paired difference with its clustered and independent 95 % intervals, the sign-flip p-value over users and "
      "the trials per user a difference of detect_pct points needs. Raises for folders that are not of one grid.");
}
