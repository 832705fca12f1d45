// `hitf face-dataset` (training data for the embedded detector and embedder) and `hitf
// identity-eval` (the identity study).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <random>
#include <set>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/output_folder.h"
#include "harness/studies/identity_study.h"
#include "harness/internal/study_util.h"
#include "stats/stats.h"
#include "memory/memory.h"

namespace hitf::harness {
namespace {

using internal::Round4;
using internal::WriteJson;

using stats::Median;



}  // namespace

// ---------------------------------------------------------------------------------------------
// hitf face-dataset

nlohmann::json WriteFaceDataset(const FaceDatasetOptions& options, const ProgressFn& progress) {
  if (options.identities < 2) throw InputError("--identities", "", "must be at least 2");
  if (options.frames_per_identity < 1) throw InputError("--frames", "", "must be at least 1");
  if (options.empty_share < 0 || options.empty_share >= 1) throw InputError("--empty-share", "", "must lie in [0, 1)");
  const auto subjects = SyntheticIdentities("train", options.identities);
  FaceStage stage;
  sim::World& world = *stage.world;
  StagedFolder staged(options.out, "face-dataset");
  const auto dir = staged.path();
  for (const char* sub : {"detector", "crops", "samples"}) std::filesystem::create_directories(dir / sub);
  internal::NpyU8Writer frames(dir / "detector/frames.npy", {identity::kDetectorInputHeight, identity::kDetectorInputWidth, 3});
  internal::NpyU8Writer crops(dir / "crops/crops.npy", {identity::kFaceCropSize, identity::kFaceCropSize, 3});
  std::vector<float> targets;
  nlohmann::json labels = nlohmann::json::array();
  std::mt19937_64 rng(SubSeed(options.seed, "face_dataset"));
  std::uniform_real_distribution<double> u(0, 1), sym(-1, 1);
  const auto presets = KeysOf(world.manifest().lighting_presets);
  const int total = options.identities * options.frames_per_identity;
  int done = 0, samples = 0;
  for (size_t i = 0; i < subjects.size(); ++i) {
    world.SetFaceAppearance(subjects[i].face);
    for (int k = 0; k < options.frames_per_identity; ++k) {
      // the light: a preset with its intensity and tint varied
      sim::LightingPreset light = world.manifest().lighting_presets.at(presets[size_t(u(rng) * presets.size()) % presets.size()]);
      const double gain = 0.7 + 0.6 * u(rng);
      light.light_scale *= gain;
      light.headlight_ambient *= gain;
      light.headlight_diffuse *= gain;
      for (auto& t : light.tint) t = float(std::clamp(t * (0.9 + 0.2 * u(rng)), 0.0, 1.0));
      world.SetLighting(light);
      const bool empty = u(rng) < options.empty_share;
      world.SetUserPresent(!empty);
      world.SetFaceConditions(sim::SampleFaceConditions(rng, options.variation));
      const identity::FaceFrame f = FaceFrameOf(world, *stage.renderer);
      cv::Mat small;
      cv::resize(f.rgb, small, cv::Size(identity::kDetectorInputWidth, identity::kDetectorInputHeight), 0, 0, cv::INTER_AREA);
      frames.AppendBytes(small.data, small.total() * small.elemSize());
      const auto box = world.FaceBoxPx("face");
      const double w = f.rgb.cols, h = f.rgb.rows;
      if (box) {
        targets.insert(targets.end(), {1.0f, float((box->at(0) + box->at(2)) / 2 / w), float((box->at(1) + box->at(3)) / 2 / h),
                                       float((box->at(2) - box->at(0)) / w), float((box->at(3) - box->at(1)) / h)});
        // two crops around the true box, shifted and scaled as a detector's box would be
        for (int c = 0; c < 2; ++c) {
          const double bw = box->at(2) - box->at(0), bh = box->at(3) - box->at(1);
          const double dx = 0.06 * bw * sym(rng), dy = 0.06 * bh * sym(rng), scale = 1 + 0.08 * sym(rng);
          const double cx = (box->at(0) + box->at(2)) / 2 + dx, cy = (box->at(1) + box->at(3)) / 2 + dy;
          const cv::Mat crop = identity::FaceCrop(f.rgb, {cx - bw * scale / 2, cy - bh * scale / 2, cx + bw * scale / 2, cy + bh * scale / 2});
          crops.AppendBytes(crop.data, crop.total() * crop.elemSize());
          labels.push_back(int(i));
        }
      } else {
        targets.insert(targets.end(), {0.0f, 0.0f, 0.0f, 0.0f, 0.0f});
      }
      if (samples < 24 && k == 0) {
        cv::Mat bgr;
        cv::cvtColor(f.rgb, bgr, cv::COLOR_RGB2BGR);
        cv::imwrite((dir / "samples" / (subjects[i].user_id + ".png")).string(), bgr);
        ++samples;
      }
      ++done;
      if (progress && done % 100 == 0) progress(done, total, subjects[i].user_id);
    }
  }
  frames.Close();
  crops.Close();
  sim::WriteNpy(cv::Mat(int(targets.size() / 5), 5, CV_32F, targets.data()), dir / "detector/targets.npy");
  WriteJson(dir / "crops/labels.json", labels);
  const nlohmann::json meta = {{"kind", "hitf face dataset"}, {"identities", options.identities}, {"split", "train"},
                               {"frames", total}, {"frames_per_identity", options.frames_per_identity},
                               {"crops", labels.size()}, {"seed", options.seed}, {"empty_share", options.empty_share},
                               {"detector_input", {identity::kDetectorInputHeight, identity::kDetectorInputWidth, 3}},
                               {"crop_size", identity::kFaceCropSize}, {"crop_scale", identity::kFaceCropScale},
                               {"git_revision", GitRevision()}};
  WriteJson(dir / "dataset.json", meta);
  staged.Commit();
  return meta;
}

// ---------------------------------------------------------------------------------------------
// hitf identity-eval

namespace {

// what the vote and a frame said about one probe frame of a subject
struct Probe {
  bool genuine = false;       // the subject is in the gallery
  std::optional<std::string> frame_user, window_user;
  bool window_valid = false;  // the vote has seen a full window of this subject
  bool window_disjoint = false;  // ... and this window shares no frame with the subject's previous counted one
  double elapsed_ms = 0;
};

// which probes a rate counts: every frame, every full window (each frame's, overlapping), or the
// full windows that share no frame (frames W, 2W, 3W, ... of each subject)
enum class Counted { kFrames, kSlidingWindows, kDisjointWindows };

bool InGallery(size_t i) { return i % 4 != 1 && i % 8 != 7; }

// FAR: impostors' frames (or windows) that name an enrolled user, over impostors' frames (the false
// positive identification rate); FRR: enrolled people's frames that do not name them, over theirs
// (misidentified ones included); misidentified: enrolled people's frames that name someone else
// (the 95 % upper bound of FAR by the exact binomial rule, treating the counted probes as
// independent: nearer the truth for disjoint windows than for sliding ones, which share frames)
nlohmann::json Rates(const std::vector<Probe>& probes, const std::vector<std::string>& truth, Counted counted) {
  int genuine = 0, impostor = 0, false_accepts = 0, false_rejects = 0, misidentified = 0;
  const bool windows = counted != Counted::kFrames;
  for (size_t i = 0; i < probes.size(); ++i) {
    const Probe& p = probes[i];
    if (windows && !p.window_valid) continue;
    if (counted == Counted::kDisjointWindows && !p.window_disjoint) continue;
    const auto& said = windows ? p.window_user : p.frame_user;
    if (p.genuine) {
      ++genuine;
      const bool right = said && *said == truth[i];
      false_rejects += !right;
      misidentified += said && !right;
    } else {
      ++impostor;
      false_accepts += said.has_value();
    }
  }
  auto pct = [](int a, int b) { return b ? Round4(100.0 * a / b) : 0.0; };
  return {{"genuine", genuine}, {"impostor", impostor}, {"far_pct", pct(false_accepts, impostor)},
          {"far_upper95_pct", Round4(100.0 * stats::BinomialUpper95(false_accepts, impostor))}, {"frr_pct", pct(false_rejects, genuine)},
          {"misidentified_pct", pct(misidentified, genuine)}, {"false_accepts", false_accepts}, {"false_rejects", false_rejects},
          {"misidentified", misidentified}};
}

// the study's fixed parts and running counts, shared by its stages
struct IdentityRun {
  const IdentityEvalOptions& options;
  const ProgressFn& progress;
  FaceStage& stage;
  identity::Identifier& identifier;
  identity::Gallery gallery;
  std::vector<size_t> members;  // the enrolled subjects
  bool cosine = false;          // the metric is a similarity (else a distance)
  int total = 0, done = 0;
};

// the gallery, enrolled in bright light; returns the enrollment frames with no face found
int Enroll(IdentityRun& run) {
  const IdentityEvalOptions& options = run.options;
  sim::World& world = *run.stage.world;
  world.SetLighting("bright");
  int enroll_misses = 0;
  for (size_t i = 0; i < options.subjects.size(); ++i) {
    if (!InGallery(i) || !options.subjects[i].consent_biometric) continue;
    auto e = EnrollmentEmbeddings(world, *run.stage.renderer, run.identifier, options.subjects[i].face, options.enroll_frames,
                                  SubSeed(options.seed, "enroll." + options.subjects[i].user_id));
    enroll_misses += options.enroll_frames - int(e.size());
    if (e.empty()) continue;
    run.gallery[options.subjects[i].user_id] = std::move(e);
    run.members.push_back(i);
  }
  return enroll_misses;
}

// what one lighting's probe frames said, with the verification scores and the timings
struct ProbeResults {
  std::vector<Probe> probes;
  std::vector<std::string> truth;
  std::vector<double> genuine_scores, impostor_scores, times;
  int no_face = 0;
};

// every subject seated for options.frames probe frames under the current lighting
ProbeResults ProbeSubjects(IdentityRun& run, const std::string& lighting) {
  const IdentityEvalOptions& options = run.options;
  sim::World& world = *run.stage.world;
  identity::Identifier* identifier = &run.identifier;
  const bool cosine = run.cosine;
  ProbeResults r;
  for (size_t i = 0; i < options.subjects.size(); ++i) {
    const FaceSubject& s = options.subjects[i];
    const bool genuine = run.gallery.count(s.user_id) > 0;
    world.SetFaceAppearance(s.face);
    world.SetUserPresent(true);
    identifier->ResetVote();
    std::mt19937_64 rng(SubSeed(options.seed, "probe." + lighting + "." + s.user_id));
    for (int k = 0; k < options.frames; ++k) {
      world.SetFaceConditions(sim::SampleFaceConditions(rng));
      const identity::FaceFrame frame = FaceFrameOf(world, *run.stage.renderer);
      const auto active = identifier->Observe(frame);
      const auto& f = identifier->last_frame();
      Probe p;
      p.genuine = genuine;
      p.frame_user = f.user;
      p.window_user = active;
      p.window_valid = k + 1 >= options.setup.vote.window;  // the vote has seen a full window of this subject
      p.window_disjoint = (k + 1) % options.setup.vote.window == 0;
      p.elapsed_ms = f.elapsed_ms;
      r.times.push_back(f.elapsed_ms);
      r.no_face += !f.face_found;
      r.probes.push_back(p);
      r.truth.push_back(s.user_id);
      // the verification scores for the ROC: against the own templates, and against every other member's
      if (f.face_found && !f.embedding.empty()) {
        for (const auto& [user, templates] : run.gallery) {
          double best = cosine ? -1e9 : 1e9;
          for (const auto& t : templates) {
            const double d = identity::CompareEmbeddings(identifier->match().metric, f.embedding, t);
            best = cosine ? std::max(best, d) : std::min(best, d);
          }
          (user == s.user_id ? r.genuine_scores : r.impostor_scores).push_back(best);
        }
      }
    }
    if (run.progress) run.progress(++run.done, run.total, lighting + " " + s.user_id);
  }
  return r;
}

struct SwitchResults {
  std::vector<double> switch_frames;
  int switch_failures = 0;
  int first_unconfirmed = 0;  // trials whose first person the vote never confirmed
};

// switches: member A sits, then member B takes the seat; frames until the vote confirms B
SwitchResults Switches(IdentityRun& run, const std::string& lighting) {
  const IdentityEvalOptions& options = run.options;
  sim::World& world = *run.stage.world;
  identity::Identifier* identifier = &run.identifier;
  const std::vector<size_t>& members = run.members;
  SwitchResults r;
  for (size_t m = 0; members.size() >= 2 && m < members.size(); ++m) {
    const FaceSubject& a = options.subjects[members[m]];
    const FaceSubject& b = options.subjects[members[(m + 1) % members.size()]];
    std::mt19937_64 rng(SubSeed(options.seed, "switch." + lighting + "." + a.user_id));
    identifier->ResetVote();
    world.SetUserPresent(true);
    world.SetFaceAppearance(a.face);
    for (int k = 0; k < 15; ++k) {
      world.SetFaceConditions(sim::SampleFaceConditions(rng));
      identifier->Observe(FaceFrameOf(world, *run.stage.renderer));
    }
    r.first_unconfirmed += identifier->active_user() != a.user_id;
    world.SetFaceAppearance(b.face);
    int confirmed = -1;
    for (int k = 0; k < options.switch_frames && confirmed < 0; ++k) {
      world.SetFaceConditions(sim::SampleFaceConditions(rng));
      const auto active = identifier->Observe(FaceFrameOf(world, *run.stage.renderer));
      if (active && *active == b.user_id) confirmed = k + 1;
    }
    if (confirmed < 0) ++r.switch_failures;
    else r.switch_frames.push_back(confirmed);
    if (run.progress) run.progress(++run.done, run.total, lighting + " switch to " + b.user_id);
  }
  return r;
}

// the ROC over thresholds (verification: each probe frame against each member's templates) into
// `roc_csv`; returns the equal error rate
double WriteRoc(const ProbeResults& r, bool cosine, const std::string& lighting, std::ofstream& roc_csv) {
  const std::vector<double>& genuine_scores = r.genuine_scores;
  const std::vector<double>& impostor_scores = r.impostor_scores;
  std::set<double> thresholds;
  for (int k = 0; k <= 200; ++k) thresholds.insert(cosine ? -1.0 + k * 0.01 : k * 0.01 * (impostor_scores.empty() ? 1.0 : *std::max_element(impostor_scores.begin(), impostor_scores.end())));
  double eer = 100, eer_gap = 1e9;
  for (double t : thresholds) {
    auto accepted = [&](double d) { return cosine ? d >= t : d < t; };
    const double far = impostor_scores.empty() ? 0 : 100.0 * std::count_if(impostor_scores.begin(), impostor_scores.end(), accepted) / impostor_scores.size();
    const double frr = genuine_scores.empty() ? 0 : 100.0 * (genuine_scores.size() - std::count_if(genuine_scores.begin(), genuine_scores.end(), accepted)) / genuine_scores.size();
    roc_csv << lighting << "," << t << "," << far << "," << frr << "\n";
    if (std::abs(far - frr) < eer_gap) eer_gap = std::abs(far - frr), eer = (far + frr) / 2;
  }
  return eer;
}

// one lighting's results: probes, switches and the ROC (its rows into `roc_csv`)
nlohmann::json EvaluateLighting(IdentityRun& run, const std::string& lighting, std::ofstream& roc_csv) {
  run.stage.world->SetLighting(lighting);
  const ProbeResults pr = ProbeSubjects(run, lighting);
  const SwitchResults sr = Switches(run, lighting);
  const double eer = WriteRoc(pr, run.cosine, lighting, roc_csv);
  const std::vector<Probe>& probes = pr.probes;
  const std::vector<size_t>& members = run.members;
  nlohmann::json l;
  l["per_frame"] = Rates(probes, pr.truth, Counted::kFrames);
  l["per_frame"]["no_face_pct"] = Round4(100.0 * pr.no_face / std::max<size_t>(1, probes.size()));
  l["per_window"] = Rates(probes, pr.truth, Counted::kSlidingWindows);
  l["per_disjoint_window"] = Rates(probes, pr.truth, Counted::kDisjointWindows);
  l["switch_frames_median"] = Median(sr.switch_frames);
  l["switch_frames_p95"] = stats::NearestRankQuantile(sr.switch_frames, 0.95);
  l["switch_trials"] = members.size() >= 2 ? members.size() : 0;
  l["switch_failures"] = sr.switch_failures;
  l["switch_first_unconfirmed"] = sr.first_unconfirmed;
  l["verification_eer_pct"] = Round4(eer);
  l["identify_ms"] = {{"median", Round4(Median(pr.times))}, {"p90", Round4(stats::NearestRankQuantile(pr.times, 0.9))}, {"frames", pr.times.size()}};
  return l;
}

}  // namespace

nlohmann::json EvaluateIdentity(const IdentityEvalOptions& options, const ProgressFn& progress) {
  if (options.subjects.size() < 3) throw InputError("identity-eval", "subjects", "needs at least 3 people");
  if (options.frames < 1 || options.enroll_frames < 1 || options.switch_frames < 1) throw InputError("--frames", "", "must be at least 1");
  auto identifier = identity::MakeIdentifier(options.identity, options.setup);
  if (identity::IdentityNeedsGroundTruth(options.identity)) throw InputError("--identity", "", "the oracle sees no faces; evaluate embedded or sface");
  FaceStage stage;
  sim::World& world = *stage.world;
  for (const auto& l : options.lighting) world.SetLighting(l);  // fails early on an unknown preset
  StagedFolder staged(options.out, "identity-eval");
  const auto dir = staged.path();

  IdentityRun run{options, progress, stage, *identifier};
  const int enroll_misses = Enroll(run);
  const std::vector<size_t>& members = run.members;
  identifier->SetGallery(run.gallery);
  run.total = int(options.lighting.size() * (options.subjects.size() + members.size()));

  nlohmann::json per_lighting = nlohmann::json::object();
  std::ofstream roc_csv(dir / "roc.csv");
  roc_csv << "lighting,threshold,far_pct,frr_pct\n";
  run.cosine = identifier->match().metric == identity::Metric::kCosine;
  for (const auto& lighting : options.lighting) per_lighting[lighting] = EvaluateLighting(run, lighting, roc_csv);
  roc_csv.close();
  std::map<std::string, int> splits;
  for (const auto& s : options.subjects) ++splits[s.split.empty() ? "none" : s.split];
  const nlohmann::json eval = {{"kind", "hitf identity eval"}, {"identity", identifier->name()}, {"model", identifier->model_id()},
                               {"metric", identity::MetricName(identifier->match().metric)}, {"threshold", identifier->match().threshold},
                               {"best_of", identifier->match().best_of}, {"margin", identifier->match().margin},
                               {"vote", {{"window", options.setup.vote.window}, {"threshold", options.setup.vote.threshold},
                                         {"min_mean_confidence", options.setup.vote.min_mean_confidence}}},
                               {"subjects", options.subjects.size()}, {"splits", splits}, {"gallery", members.size()},
                               {"impostors", options.subjects.size() - members.size()}, {"enroll_frames", options.enroll_frames},
                               {"enroll_misses", enroll_misses}, {"frames", options.frames}, {"seed", options.seed},
                               {"lighting", per_lighting}, {"git_revision", GitRevision()}};
  WriteJson(dir / "eval.json", eval);
  sim::WriteTextFile(dir / "summary.md", IdentityEvalMarkdown(eval));
  staged.Commit();
  return eval;
}

std::string IdentityEvalMarkdown(const nlohmann::json& eval) {
  std::string md = "# Identity study\n\n";
  md += "Backend `" + eval["identity"].get<std::string>() + "` (" + eval["model"].get<std::string>() + "), metric " +
        eval["metric"].get<std::string>() + ", threshold " + JsonText(eval["threshold"]) +
        " (a person's score: the mean of their " + JsonText(eval["best_of"]) + " most similar templates), margin over the second-nearest " +
        JsonText(eval.value("margin", nlohmann::json(0))) + "; vote W = " + JsonText(eval["vote"]["window"]) +
        ", T = " + JsonText(eval["vote"]["threshold"]) + ", confidence floor " + JsonText(eval["vote"]["min_mean_confidence"]) + ".\n";
  md += std::to_string(eval["subjects"].get<int>()) + " people (" + JsonText(eval["splits"]) + "): " + JsonText(eval["gallery"]) +
        " enrolled with " + JsonText(eval["enroll_frames"]) + " frames each, " + JsonText(eval["impostors"]) + " impostors; " +
        JsonText(eval["frames"]) + " probe frames per person and lighting.\n\n";
  md += "| lighting | frame FAR % | frame FRR % | no face % | window FAR % | window FRR % | switch frames median | p95 | switch failures | EER % | ms/frame |\n";
  md += "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [l, v] : eval["lighting"].items()) {
    md += "| " + l + " | " + JsonText(v["per_frame"]["far_pct"]) + " | " + JsonText(v["per_frame"]["frr_pct"]) + " | " +
          JsonText(v["per_frame"]["no_face_pct"]) + " | " + JsonText(v["per_window"]["far_pct"]) + " | " + JsonText(v["per_window"]["frr_pct"]) +
          " | " + JsonText(v["switch_frames_median"]) + " | " + JsonText(v["switch_frames_p95"]) + " | " + JsonText(v["switch_failures"]) + "/" +
          JsonText(v["switch_trials"]) + " | " + JsonText(v["verification_eer_pct"]) + " | " + JsonText(v["identify_ms"]["median"]) + " |\n";
  }
  md += "\nImpostor windows and the 95 % upper bound of FAR (exact binomial, one-sided), sliding windows (every frame's, "
        "overlapping) beside disjoint ones (frames W, 2W, ... of each person: fewer, but nearer independent):\n\n";
  md += "| lighting | sliding: impostor windows | false accepts | FAR % | FAR upper 95 % | FRR % | disjoint: impostor windows | false accepts | FAR % | FAR upper 95 % | FRR % |\n";
  md += "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [l, v] : eval["lighting"].items()) {
    md += "| " + l;
    for (const char* kind : {"per_window", "per_disjoint_window"}) {
      const auto& w = v.value(kind, nlohmann::json::object());
      for (const char* field : {"impostor", "false_accepts", "far_pct", "far_upper95_pct", "frr_pct"}) md += " | " + JsonText(w.value(field, nlohmann::json()));
    }
    md += " |\n";
  }
  md += "\nFAR: an impostor's frames (or vote windows) that name an enrolled person, over the impostors' (the false positive "
        "identification rate). FRR: an enrolled person's frames (or windows) that do not name them, over theirs (misidentified "
        "ones included). A window is the vote's state after each frame once it has seen W frames of the person. EER: single-frame "
        "verification against each enrolled person's templates (roc.csv).\n";
  return md;
}

}  // namespace hitf::harness
