// The experiment spec: the one table of an ablation's parameters.
#include "harness/experiment_spec.h"

#include <algorithm>
#include <cmath>

#include "harness/protocols.h"
#include "identity/identity.h"
#include "pipeline/pipeline.h"

namespace hitf::harness {
namespace {

using O = AblationOptions;
using P = Param<O>;
using Json = nlohmann::json;

// the makers below take `field`, a generic lambda from the options to the member it reads and writes

template <typename F>
P Int(std::string key, std::string flag, std::string value_name, double min, double max, std::string help, F field) {
  P p{std::move(key), std::move(flag), ParamType::kInteger, std::move(value_name), std::move(help), min, max};
  p.get = [field](const O& o) { return Json(field(o)); };
  p.set = [field](O& o, const Json& v) { field(o) = int(v.get<int64_t>()); };
  return p;
}

template <typename F>
P Number(std::string key, std::string flag, std::string value_name, double min, double max, std::string help, F field) {
  P p{std::move(key), std::move(flag), ParamType::kNumber, std::move(value_name), std::move(help), min, max};
  p.get = [field](const O& o) { return Json(field(o)); };
  p.set = [field](O& o, const Json& v) { field(o) = v.get<double>(); };
  return p;
}

template <typename F>
P Flag(std::string key, std::string flag, std::string help, F field) {
  P p{std::move(key), std::move(flag), ParamType::kFlag, "", std::move(help)};
  p.get = [field](const O& o) { return Json(field(o)); };
  p.set = [field](O& o, const Json& v) { field(o) = v.get<bool>(); };
  return p;
}

// a string or a path (std::filesystem::path converts both ways)
template <typename F>
P Text(std::string key, std::string flag, std::string value_name, std::string help, F field, std::vector<std::string> choices = {}) {
  P p{std::move(key), std::move(flag), ParamType::kText, std::move(value_name), std::move(help)};
  p.choices = std::move(choices);
  p.get = [field](const O& o) { return Json(std::string(field(o))); };
  p.set = [field](O& o, const Json& v) { field(o) = v.get<std::string>(); };
  return p;
}

template <typename F>
P List(std::string key, std::string flag, std::string value_name, std::string help, F field, std::vector<std::string> choices = {}) {
  P p{std::move(key), std::move(flag), ParamType::kList, std::move(value_name), std::move(help)};
  p.choices = std::move(choices);
  p.get = [field](const O& o) { return Json(field(o)); };
  p.set = [field](O& o, const Json& v) { field(o) = v.get<std::vector<std::string>>(); };
  return p;
}

// an enum held in the options, named by its table's functions
template <typename E>
P Choice(std::string key, std::string flag, std::string help, E O::*member, std::string_view (*name)(E), std::vector<E> values) {
  std::vector<std::string> names;
  for (E v : values) names.emplace_back(name(v));
  P p{std::move(key), std::move(flag), ParamType::kText, "NAME", std::move(help)};
  p.choices = names;
  p.get = [member, name](const O& o) { return Json(std::string(name(o.*member))); };
  p.set = [member, name, values](O& o, const Json& v) {
    for (E e : values) {
      if (name(e) == v.get<std::string>()) o.*member = e;
    }
  };
  return p;
}

std::vector<P> ProtocolParams() {
  return {
      Choice<Protocol>("protocol", "protocol",
                       "paper (the paper's Table 3: the user's own desk, new objects one at a time), tidy (the scripted multi-user "
                       "episodes of --episodes), sessions (ten sessions per user with corrections: a learning curve) or office (working days at a "
                       "shared desk: enrolled people, strangers and refusers, seats changing hands unannounced)",
                       &O::protocol, ProtocolName, {Protocol::kPaper, Protocol::kTidy, Protocol::kSessions, Protocol::kOffice}),
      Choice<pipeline::CommitPolicy>("commit_policy", "commit-policy",
                                     "which settled scenes S3's store keeps: tidy_ups (the desk as the user sets it up, after each tidy "
                                     "and as they leave it) or every_change (the paper's rule)",
                                     &O::commit_policy, pipeline::CommitPolicyName,
                                     {pipeline::CommitPolicy::kTidyUps, pipeline::CommitPolicy::kEveryChange}),
      Int("paper.trials_per_user", "trials", "N", 1, 100, "paper protocol: trials per user", [](auto& o) -> auto& { return o.paper.trials_per_user; }),
      Int("paper.desk_objects", "paper-desk-objects", "N", 1, 40, "paper protocol: objects on the user's arranged desk",
          [](auto& o) -> auto& { return o.paper.desk_objects; }),
      Int("paper.new_objects", "paper-new-objects", "N", 1, 20, "paper protocol: new objects per trial, brought one at a time",
          [](auto& o) -> auto& { return o.paper.new_objects; }),
      Int("paper.history_sessions", "paper-history-sessions", "N", 0, 20, "paper protocol: earlier sessions before each trial (S3's history)",
          [](auto& o) -> auto& { return o.paper.history_sessions; }),
      Int("paper.history_pool", "paper-history-pool", "N", 0, 60, "paper protocol: objects the earlier sessions draw from",
          [](auto& o) -> auto& { return o.paper.history_pool; }),
      Int("paper.history_objects", "paper-history-objects", "N", 1, 40, "paper protocol: objects per earlier session",
          [](auto& o) -> auto& { return o.paper.history_objects; }),
      Number("paper.inferable_share", "paper-inferable-share", "X", 0, 1,
             "paper protocol: the share of new objects built to have same-rule evidence on the desk",
             [](auto& o) -> auto& { return o.paper.inferable_share; }),
      Number("paper.handover_share", "handover-share", "X", 0, 1,
             "paper protocol: the share of trials whose user takes the seat from another user unannounced",
             [](auto& o) -> auto& { return o.paper.handover_share; }),
      Int("sessions.sessions", "sessions", "N", 1, 100, "sessions protocol: sessions per user", [](auto& o) -> auto& { return o.sessions.sessions; }),
      Int("sessions.pool_objects", "sessions-pool-objects", "N", 1, 60, "sessions protocol: the user's own objects, which recur",
          [](auto& o) -> auto& { return o.sessions.pool_objects; }),
      Int("sessions.desk_objects", "sessions-desk-objects", "N", 1, 40, "sessions protocol: objects the user sets up per session",
          [](auto& o) -> auto& { return o.sessions.desk_objects; }),
      Int("sessions.new_objects", "sessions-new-objects", "N", 1, 20, "sessions protocol: objects brought one at a time per session",
          [](auto& o) -> auto& { return o.sessions.new_objects; }),
      Int("office.days", "office-days", "N", 1, 200, "office protocol: working days (episodes)", [](auto& o) -> auto& { return o.office.days; }),
      Int("office.enrolled", "office-enrolled", "N", 1, 200,
          "office protocol: people in the gallery (the profiles' members, topped up with synthetic identities)",
          [](auto& o) -> auto& { return o.office.enrolled; }),
      Int("office.strangers", "office-strangers", "N", 0, 50, "office protocol: profile users never enrolled (visitors)",
          [](auto& o) -> auto& { return o.office.strangers; }),
      Int("office.refusers", "office-refusers", "N", 0, 50, "office protocol: members who refused biometric consent",
          [](auto& o) -> auto& { return o.office.refusers; }),
      Int("office.visits", "office-visits", "N", 1, 500, "office protocol: sittings per day", [](auto& o) -> auto& { return o.office.visits; }),
      Int("office.new_objects", "office-new-objects", "N", 1, 20, "office protocol: objects brought per sitting, each decided",
          [](auto& o) -> auto& { return o.office.new_objects; }),
      Number("office.swap_share", "office-swap-share", "X", 0, 1,
             "office protocol: the share of sittings that take the seat from the person there, unannounced",
             [](auto& o) -> auto& { return o.office.swap_share; }),
      Number("office.lighting_share", "office-lighting-share", "X", 0, 1,
             "office protocol: the share of sittings before which the light changes (bright <-> dim)",
             [](auto& o) -> auto& { return o.office.lighting_share; }),
  };
}

std::vector<P> GridParams() {
  P configs{"configs", "configs", ParamType::kList, "LIST", "ablation configs to run (S1, S2, S3)"};
  configs.get = [](const O& o) {
    Json j = Json::array();
    for (auto c : o.configs) j.push_back(std::string(reasoning::AblationConfigName(c)));
    return j;
  };
  configs.set = [](O& o, const Json& v) {
    o.configs.clear();
    for (const auto& c : v) o.configs.push_back(reasoning::ParseAblationConfig(c.get<std::string>()));
    if (o.configs.empty()) throw InputError("", "", "names no config");
  };
  return {
      configs,
      Text("users", "users", "DIR|FILE", "simulated user profiles, a folder with dev/ and test/ (default: the shipped scenes/users)",
           [](auto& o) -> auto& { return o.users; }),
      Text("episodes", "episodes", "DIR|FILE", "tidy protocol: episode scripts (default: the shipped scenes/episodes)",
           [](auto& o) -> auto& { return o.episodes; }),
      Int("seeds", "seeds", "N", 1, 1000, "seeds per episode (0..N-1)", [](auto& o) -> auto& { return o.seeds; }),
      List("lighting", "lighting", "LIST", "run every episode under each starting preset (default: each script's own)",
           [](auto& o) -> auto& { return o.lighting; }),
      Flag("quick", "quick", "a smoke run for tests: 1 seed; paper: 1 trial per user; sessions: 2 sessions; tidy: the first 3 episodes",
           [](auto& o) -> auto& { return o.quick; }),
  };
}

// the reasoner's options: one nested parameter, the reasoner config's own JSON
P ReasonerParam() {
  P p{"reasoner", "", ParamType::kJson, "", "the reasoner's options (a reasoner config: backend, llm, llm_cache, policy, ...)"};
  p.get = [](const O& o) { return o.reasoner.ToJson(); };
  p.set = [](O& o, const Json& v) {
    const JsonLimits limits = o.reasoner.json_limits;
    o.reasoner = reasoning::ReasonerOptions::FromJson(v, "reasoner");
    o.reasoner.json_limits = limits;
  };
  return p;
}

std::vector<P> PerceptionParams() {
  return {
      Text("perception", "perception", "NAME",
           "perception backend: embedded (the project's CNN on depth-plane segments), onnx (your YOLOv5 + CLIP files) or oracle (ground truth)",
           [](auto& o) -> auto& { return o.perception; }),
      Text("perception_models", "perception-models", "DIR", "embedded: a model folder from tools/train_perception (default: assets/models/perception)",
           [](auto& o) -> auto& { return o.perception_models; }),
      Text("onnx_files.detector", "yolo", "FILE", "onnx: a YOLOv5 ONNX (input 1x3xSxS, output 1xNx(5+C))",
           [](auto& o) -> auto& { return o.onnx_files.detector; }),
      Text("onnx_files.detector_classes", "yolo-classes", "FILE", "onnx: the detector's class words, one per line",
           [](auto& o) -> auto& { return o.onnx_files.detector_classes; }),
      Text("onnx_files.clip_image", "clip-image", "FILE", "onnx: a CLIP image encoder ONNX (input 1x3xRxR, output 1xD)",
           [](auto& o) -> auto& { return o.onnx_files.clip_image; }),
      Text("onnx_files.clip_text", "clip-text", "FILE",
           "onnx: JSON text embeddings of the attribute prompts ({\"color\": {\"red\": [D numbers], ...}, \"shape\": ..., \"material\": ...})",
           [](auto& o) -> auto& { return o.onnx_files.clip_text; }),
      Flag("depth_noise", "depth-noise", "the desk camera's depth has a structured-light camera's errors", [](auto& o) -> auto& { return o.depth_noise; }),
      Flag("participants_consent", "participants-consent",
           "the simulated users were recruited with their consent to history and face templates: a profile that states no "
           "\"consent\" is taken as consenting (--no-participants-consent: as consenting to nothing, as hitf enroll does)",
           [](auto& o) -> auto& { return o.participants_consent; }),
  };
}

// the match rule: unset (null: the backend's own), or a metric with its threshold; a metric without
// a threshold (or the reverse) is held with a marker and refused by CheckExperimentSpec
constexpr auto kNoMetric = identity::Metric(-1);

identity::MatchOptions& MatchOf(O& o) {
  if (!o.identity_setup.match) o.identity_setup.match = identity::MatchOptions{kNoMetric, std::nan("")};
  return *o.identity_setup.match;
}

std::vector<P> MatchParams() {
  P metric{"identity_match.metric", "identity-metric", ParamType::kText, "NAME",
           "cosine | euclidean | euclidean_l2 (default: the backend's; the paper's tau = 10.734 is euclidean)"};
  metric.choices = {"cosine", "euclidean", "euclidean_l2"};
  metric.nullable = true;
  metric.get = [](const O& o) {
    const auto& m = o.identity_setup.match;
    return m && m->metric != kNoMetric ? Json(std::string(identity::MetricName(m->metric))) : Json();
  };
  metric.set = [](O& o, const Json& v) {
    if (!v.is_null()) MatchOf(o).metric = identity::ParseMetric(v.get<std::string>(), "identity_match.metric");
  };
  P threshold{"identity_match.threshold", "identity-threshold", ParamType::kNumber, "X",
              "the match threshold for the metric (default: the backend's: embedded's from its manifest, sface 0.363 cosine)", -1, 1e6};
  threshold.nullable = true;
  threshold.get = [](const O& o) {
    const auto& m = o.identity_setup.match;
    return m && !std::isnan(m->threshold) ? Json(m->threshold) : Json();
  };
  threshold.set = [](O& o, const Json& v) {
    if (!v.is_null()) MatchOf(o).threshold = v.get<double>();
  };
  P best_of{"identity_best_of", "identity-best-of", ParamType::kInteger, "K",
            "a user's match score: the mean of their K most similar templates (default: the backend's)", 1, 1000};
  best_of.nullable = true;
  best_of.get = [](const O& o) { return o.identity_setup.best_of ? Json(*o.identity_setup.best_of) : Json(); };
  best_of.set = [](O& o, const Json& v) {
    if (!v.is_null()) o.identity_setup.best_of = int(v.get<int64_t>());
  };
  P margin{"identity_margin", "identity-margin", ParamType::kNumber, "M",
           "open-set rule: a frame names its nearest user only when that user scores at least M better than the second-nearest (default: the backend's; 0 is the paper's rule)", 0, 2};
  margin.nullable = true;
  margin.get = [](const O& o) { return o.identity_setup.margin ? Json(*o.identity_setup.margin) : Json(); };
  margin.set = [](O& o, const Json& v) {
    if (!v.is_null()) o.identity_setup.margin = v.get<double>();
  };
  return {metric, threshold, best_of, margin};
}

std::vector<P> IdentityParams() {
  std::vector<P> params = {
      Text("identity", "identity", "NAME",
           "identity backend (S3's in an ablation): embedded (the project's face detector and embedder), sface (your YuNet + SFace files) or oracle (the seated user)",
           [](auto& o) -> auto& { return o.identity; }),
      Flag("identity_reference", "identity-reference", "also run S3 with the oracle identity (S3_oracle_identity) beside S3's own",
           [](auto& o) -> auto& { return o.identity_reference; }),
      Text("identity_models", "identity-models", "DIR", "embedded: a model folder from tools/train_identity (default: assets/models/identity)",
           [](auto& o) -> auto& { return o.identity_setup.models_dir; }),
      Text("sface_files.detector", "yunet", "FILE", "sface: a YuNet face detector ONNX (face_detection_yunet_2022mar.onnx)",
           [](auto& o) -> auto& { return o.identity_setup.sface.detector; }),
      Text("sface_files.recognizer", "sface", "FILE", "sface: an SFace recognizer ONNX (face_recognition_sface_2021dec.onnx)",
           [](auto& o) -> auto& { return o.identity_setup.sface.recognizer; }),
      Int("identity_vote.window", "vote-window", "W", 1, 1000, "frames in the vote's window", [](auto& o) -> auto& { return o.identity_setup.vote.window; }),
      Int("identity_vote.threshold", "vote-threshold", "T", 1, 1000, "votes a user needs in the window to be confirmed",
          [](auto& o) -> auto& { return o.identity_setup.vote.threshold; }),
      Number("identity_vote.min_mean_confidence", "vote-floor", "X", 0, 1, "the mean match confidence (0..1) those votes need",
             [](auto& o) -> auto& { return o.identity_setup.vote.min_mean_confidence; }),
  };
  for (auto& p : MatchParams()) params.push_back(std::move(p));
  return params;
}

std::vector<P> OutputParams() {
  return {
      Text("executor", "executor", "NAME", "executor backend (arm | kinematic)", [](auto& o) -> auto& { return o.executor; }),
      Text("out", "out", "DIR", "results folder", [](auto& o) -> auto& { return o.out; }),
      Flag("pictures", "pictures", "write overview PNGs before and after each tidy into OUT/pictures/", [](auto& o) -> auto& { return o.pictures; }),
      Flag("video", "video", "write an MP4 per episode run of the overview camera, with the user, step, decision and rating over it, into OUT/videos/CONFIG/",
           [](auto& o) -> auto& { return o.video; }),
  };
}

std::vector<P> AllParams() {
  std::vector<P> all;
  for (auto group : {ProtocolParams(), GridParams(), std::vector<P>{ReasonerParam()}, PerceptionParams(), IdentityParams(), OutputParams()}) {
    for (auto& p : group) all.push_back(std::move(p));
  }
  return all;
}

}  // namespace

const std::vector<Param<AblationOptions>>& ExperimentParams() {
  static const std::vector<P> params = AllParams();
  return params;
}

namespace {
// the option of the parameter at `key`
std::string FindKey(const std::string& key) {
  for (const auto& p : ExperimentParams()) {
    if (p.key == key) return p.flag;
  }
  return key;
}
}  // namespace

const Param<AblationOptions>* FindExperimentParam(const std::string& name) {
  const std::string flag = Replace(name, '_', '-');
  for (const auto& p : ExperimentParams()) {
    if (!p.flag.empty() && p.flag == flag) return &p;
  }
  return nullptr;
}

Json ExperimentSpecJson(const AblationOptions& options) { return ParamsToJson(ExperimentParams(), options); }

AblationOptions ExperimentSpecFromJson(const Json& json, const std::string& file) {
  const bool run_json = json.is_object() && json.contains("config") && json.contains("tool");
  AblationOptions o = ParamsFromJson(ExperimentParams(), run_json ? json.at("config") : json, file);
  CheckExperimentSpec(o, file);
  return o;
}

void CheckExperimentSpec(const AblationOptions& o, const std::string& file) {
  auto fail = [&](const std::string& key, const std::string& reason) { throw InputError(file, key, reason); };
  if (o.protocol != Protocol::kTidy && !o.episodes.empty()) {
    fail("episodes", "--episodes is for --protocol tidy (the paper, sessions and office protocols build their episodes from the users)");
  }
  if (!o.perception_models.empty() && o.perception != "embedded") fail("perception_models", "--perception-models is for --perception embedded");
  const std::pair<const char*, const std::filesystem::path*> onnx[] = {{"detector", &o.onnx_files.detector},
                                                                        {"detector_classes", &o.onnx_files.detector_classes},
                                                                        {"clip_image", &o.onnx_files.clip_image},
                                                                        {"clip_text", &o.onnx_files.clip_text}};
  for (const auto& [key, path] : onnx) {
    if (!path->empty() && o.perception != "onnx") fail("onnx_files." + std::string(key), "--" + FindKey("onnx_files." + std::string(key)) + " is for --perception onnx");
  }
  if (!o.identity_setup.models_dir.empty() && o.identity != "embedded") fail("identity_models", "--identity-models is for --identity embedded");
  if (!o.identity_setup.sface.detector.empty() && o.identity != "sface") fail("sface_files.detector", "--yunet is for --identity sface");
  if (!o.identity_setup.sface.recognizer.empty() && o.identity != "sface") fail("sface_files.recognizer", "--sface is for --identity sface");
  if (const auto& m = o.identity_setup.match; m && (m->metric == kNoMetric || std::isnan(m->threshold))) {
    fail("identity_match", "--identity-metric and --identity-threshold go together");
  }
  if (o.identity_setup.vote.threshold > o.identity_setup.vote.window) fail("identity_vote.threshold", "--vote-threshold must be at most --vote-window");
}

std::vector<Param<AblationOptions>> ExperimentParamGroup(std::string_view group) {
  if (group == "perception") return PerceptionParams();
  if (group == "identity") {
    std::vector<P> params;
    for (auto& p : IdentityParams()) {
      if (p.key != "identity_reference") params.push_back(std::move(p));
    }
    return params;
  }
  throw std::invalid_argument("ExperimentParamGroup: no group '" + std::string(group) + "'");
}

}  // namespace hitf::harness
