// Randomized desks for perception: `hitf dataset` (training data in YOLO, COCO and the embedded
// CNN's own crops) and `hitf perception-eval` (the recognition study on desks never trained on).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <random>
#include <set>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/output_folder.h"
#include "harness/episode.h"
#include "harness/progress.h"
#include "harness/studies/perception_study.h"
#include "harness/internal/study_util.h"
#include "stats/stats.h"
#include "perception/perception.h"

namespace hitf::harness {
using stats::Median;
using internal::NpyU8Writer;
namespace {

using internal::Round4;
using internal::WriteJson;

constexpr int kMinVisiblePixels = 25;  // an object showing fewer pixels is not expected to be found

// one randomized look at the desk, with its ground truth
struct Shot {
  sim::Frame frame;            // RGB, depth (with the camera's errors) and labels
  cv::Mat clean_depth;         // depth without them
  std::vector<std::string> on_desk;
  std::string lighting;
};

// the truth about one object in a shot
struct Truth {
  std::string name;
  const sim::ObjectInfo* info = nullptr;
  geometry::Footprint footprint;
  cv::Rect box;
  int visible_pixels = 0;
  int label = 0;
};

// one world holding the whole library off the desk; each draw puts a random subset on it
class RandomDesk {
 public:
  RandomDesk(const RandomDeskOptions& options, const sim::ObjectLibrary& library, uint64_t seed)
      : options_(options), library_(library), rng_(SubSeed(seed, "random_desk")) {
    if (options_.min_objects < 1 || options_.max_objects < options_.min_objects) {
      throw InputError("--objects", "", "the object count range must be 1 <= min <= max");
    }
    auto manifest = sim::SceneManifest::Resolve(options_.scene);
    if (options_.desk_camera_size) manifest.camera_sizes["desk_rgbd"] = *options_.desk_camera_size;
    sim::WorldOptions wo;
    wo.seed = SubSeed(seed, "random_desk.world");
    for (const auto& o : library_.objects()) wo.objects.push_back({o.name, std::nullopt, std::nullopt, true});
    wo.settle_s = 0;
    world_.emplace(sim::World::Build(manifest, library_, wo));
    renderer_ = sim::Renderer::Create(*world_, sim::GlBackendFromEnvironment());
    if (renderer_->backend() == sim::GlBackend::kNone) throw std::runtime_error("randomized desks need a GL renderer; got " + renderer_->description());
    noise_.emplace(sim::DepthNoiseOptions{.enabled = options_.depth_noise}, SubSeed(seed, "random_desk.depth_noise"));
  }

  const sim::World& world() const { return *world_; }
  const sim::Renderer& renderer() const { return *renderer_; }

  Shot Next(const std::string& preset) {
    std::uniform_real_distribution<double> u01(0, 1);
    auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * u01(rng_); };
    for (const auto& name : on_desk_) world_->ParkObject(name);
    on_desk_.clear();
    // the objects and their poses: on the desk, 1 cm apart
    std::vector<std::string> names;
    for (const auto& o : library_.objects()) names.push_back(o.name);
    std::shuffle(names.begin(), names.end(), rng_);
    const int want = std::uniform_int_distribution<int>(options_.min_objects, options_.max_objects)(rng_);
    const auto& desk = world_->manifest().desk;
    std::vector<geometry::Footprint> placed;
    for (const auto& name : names) {
      if (int(on_desk_.size()) >= want) break;
      const sim::ObjectInfo& info = library_.Get(name);
      for (int attempt = 0; attempt < 60; ++attempt) {
        // draws in a fixed order (y, then x), not in an order the compiler picks
        const double y = uniform(desk.center_xy_m.y() - desk.size_xy_m.y() / 2, desk.center_xy_m.y() + desk.size_xy_m.y() / 2);
        const double x = uniform(desk.center_xy_m.x() - desk.size_xy_m.x() / 2, desk.center_xy_m.x() + desk.size_xy_m.x() / 2);
        const Eigen::Vector2d xy(x, y);
        const double yaw = uniform(-M_PI, M_PI);
        const geometry::Footprint f = info.FootprintAt(xy, yaw);
        if (!desk.Contains(f, 0.01)) continue;
        if (std::any_of(placed.begin(), placed.end(), [&](const geometry::Footprint& p) { return p.Overlaps(f, 0.01); })) continue;
        world_->SetObjectPose(name, xy, yaw);
        placed.push_back(f);
        on_desk_.push_back(name);
        break;
      }
    }
    // the look: lighting around the preset, the desk top, the camera's pose, the user
    sim::LightingPreset light = world_->manifest().lighting_presets.at(preset);
    if (options_.vary_lighting) {
      const double s = uniform(0.6, 1.4);
      light.light_scale *= s;
      light.headlight_ambient *= uniform(0.6, 1.4);
      light.headlight_diffuse *= uniform(0.6, 1.4);
      for (auto& c : light.tint) c = float(std::clamp(c * uniform(0.85, 1.15), 0.0, 1.0));
    }
    world_->SetLighting(light);
    sim::Rgb desk_tint;
    const double desk_gain = uniform(0.6, 1.3);
    for (auto& c : desk_tint) c = float(desk_gain * uniform(0.85, 1.15));
    world_->SetDeskLook(desk_tint, uniform(0.6, 2.0));
    // (a zero jitter is no draw: a normal distribution needs a positive spread)
    std::normal_distribution<double> jitter_m(0, std::max(options_.camera_jitter_m / 2, 1e-12)),
        jitter_rad(0, std::max(options_.camera_jitter_deg * M_PI / 180 / 2, 1e-12));
    const Eigen::Vector3d offset(jitter_m(rng_), jitter_m(rng_), jitter_m(rng_));  // the offset first, then the rotation
    const Eigen::Vector3d rotation(jitter_rad(rng_), jitter_rad(rng_), jitter_rad(rng_));
    world_->SetCameraOffset("desk_rgbd", offset, rotation);
    world_->SetUserPresent(u01(rng_) < 0.5);
    world_->StepUnlessAtRest(int(std::lround(0.3 / world_->timestep_s())));
    Shot shot;
    shot.frame = renderer_->Render(*world_, "desk_rgbd", {true, true, true});
    shot.clean_depth = shot.frame.depth_m.clone();
    noise_->Apply(*world_, shot.frame);
    shot.on_desk = on_desk_;
    shot.lighting = preset;
    return shot;
  }

  // the objects that rest on the desk in this shot, with what the camera sees of them
  std::vector<Truth> TruthOf(const Shot& shot) const {
    const auto& labels = world_->SegmentationLabels();
    std::map<std::string, int> label_of;
    for (size_t i = 0; i < labels.size(); ++i) label_of[labels[i]] = int(i);
    std::vector<Truth> out;
    for (const auto& [name, footprint] : world_->FootprintsOnDesk()) {
      Truth t;
      t.name = name;
      t.info = &library_.Get(name);
      t.footprint = footprint;
      t.label = label_of.at(name);
      const cv::Mat mask = shot.frame.labels == t.label;
      t.visible_pixels = cv::countNonZero(mask);
      if (t.visible_pixels) t.box = cv::boundingRect(mask);
      out.push_back(std::move(t));
    }
    return out;
  }

 private:
  RandomDeskOptions options_;
  const sim::ObjectLibrary& library_;
  std::mt19937_64 rng_;
  std::optional<sim::World> world_;
  std::unique_ptr<sim::Renderer> renderer_;
  std::optional<sim::DepthNoise> noise_;
  std::vector<std::string> on_desk_;
};

perception::RgbdFrame PerceptionFrame(const sim::Frame& f) { return {f.camera, f.sim_time_s, f.rgb, f.depth_m}; }

std::string Numbered(int i) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06d", i);
  return buf;
}

// the head vocabularies, in a fixed order derived from the library
struct Vocab {
  std::vector<std::string> classes, colors, shapes, materials;  // classes: library categories, sorted
  explicit Vocab(const sim::ObjectLibrary& library) {
    std::set<std::string> c, s;
    for (const auto& o : library.objects()) c.insert(o.category), s.insert(o.shape);
    classes.assign(c.begin(), c.end());
    shapes.assign(s.begin(), s.end());
    colors = KeysOf(library.colors());
    materials = KeysOf(library.materials());
  }
  int ClassIndex(const std::string& category) const {
    return int(std::find(classes.begin(), classes.end(), category) - classes.begin());
  }
};

std::vector<std::string> Presets(const std::vector<std::string>& wanted, const sim::World& world) {
  const auto& presets = world.manifest().lighting_presets;
  if (wanted.empty()) return KeysOf(presets);
  for (const auto& l : wanted) {
    if (!presets.count(l)) throw InputError("--lighting", "", "unknown preset '" + l + "' (valid: " + JoinNames(KeysOf(presets)) + ")");
  }
  return wanted;
}

// the YOLO label lines of a shot's visible objects; their COCO annotations into `coco_annotations`
std::string LabelObjects(const std::vector<Truth>& truths, const Shot& shot, const Vocab& vocab, int f, const geometry::Desk& desk,
                         int& annotation_id, nlohmann::json& coco_annotations) {
  const int w = shot.frame.rgb.cols, h = shot.frame.rgb.rows;
  std::string yolo;
  for (const auto& t : truths) {
    if (t.visible_pixels < kMinVisiblePixels) continue;
    const int cls = vocab.ClassIndex(t.info->category);
    char line[128];
    std::snprintf(line, sizeof line, "%d %.6f %.6f %.6f %.6f\n", cls, (t.box.x + t.box.width / 2.0) / w, (t.box.y + t.box.height / 2.0) / h,
                  double(t.box.width) / w, double(t.box.height) / h);
    yolo += line;
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(shot.frame.labels == t.label, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    nlohmann::json polygons = nlohmann::json::array();
    for (const auto& c : contours) {
      if (c.size() < 3) continue;
      nlohmann::json poly = nlohmann::json::array();
      for (const auto& p : c) poly.push_back(p.x), poly.push_back(p.y);
      polygons.push_back(std::move(poly));
    }
    coco_annotations.push_back({{"id", ++annotation_id}, {"image_id", f + 1}, {"category_id", cls + 1},
                                {"bbox", {t.box.x, t.box.y, t.box.width, t.box.height}}, {"area", t.visible_pixels}, {"iscrowd", 0},
                                {"segmentation", polygons},
                                {"attributes", {{"color", t.info->color}, {"shape", t.info->shape}, {"material", t.info->material}, {"object", t.name}}},
                                {"position_world_m", {t.footprint.center_xy_m.x(), t.footprint.center_xy_m.y(), desk.top_z_m}}});
  }
  return yolo;
}

// a shot's COCO image entry: its files, size, lighting and camera
nlohmann::json CocoImage(int f, const std::string& stem, const std::string& preset, const Shot& shot) {
  const int w = shot.frame.rgb.cols, h = shot.frame.rgb.rows;
  const auto& cam = shot.frame.camera;
  const Eigen::Matrix4d T = cam.T_world_cam.matrix();
  nlohmann::json T_rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) T_rows.push_back({T(r, 0), T(r, 1), T(r, 2), T(r, 3)});
  return {{"id", f + 1}, {"file_name", "images/" + stem + ".png"}, {"depth_file", "depth/" + stem + ".png"},
          {"width", w}, {"height", h}, {"lighting", preset},
          {"K", {{cam.intrinsics.fx, 0, cam.intrinsics.cx}, {0, cam.intrinsics.fy, cam.intrinsics.cy}, {0, 0, 1}}},
          {"T_world_cam", T_rows}};
}

// the embedded CNN's inputs, built by the backend's own code, labelled by which object covers
// most of each segment (background when none covers half of it)
void AppendCrops(const Shot& shot, const std::vector<Truth>& truths, const geometry::Desk& desk, int f, const std::string& preset,
                 NpyU8Writer& crops, std::ofstream& crop_lines, std::map<std::string, int>& crop_counts) {
  for (auto& c : perception::EmbeddedCandidates(PerceptionFrame(shot.frame), desk)) {
    std::map<int, int> count;
    for (int r = 0; r < c.box.height; ++r) {
      for (int col = 0; col < c.box.width; ++col) {
        if (c.mask.at<uchar>(r, col)) ++count[shot.frame.labels.at<int>(c.box.y + r, c.box.x + col)];
      }
    }
    const Truth* best = nullptr;
    int best_count = 0;
    for (const auto& t : truths) {
      const auto it = count.find(t.label);
      if (it != count.end() && it->second > best_count) best = &t, best_count = it->second;
    }
    nlohmann::json row = {{"frame", f}, {"lighting", preset}};
    if (best && best_count * 2 >= c.anchored.pixels) {
      row.update({{"class", best->info->category}, {"color", best->info->color}, {"shape", best->info->shape}, {"material", best->info->material}});
    } else {
      row.update({{"class", "background"}, {"color", nullptr}, {"shape", nullptr}, {"material", nullptr}});
    }
    ++crop_counts[row["class"].get<std::string>()];
    crops.Append(c.crop);
    crop_lines << JsonText(row) << "\n";
  }
}


}  // namespace

nlohmann::json WriteDataset(const DatasetOptions& options, const ProgressFn& progress) {
  if (options.frames < 1) throw InputError("--frames", "", "must be at least 1");
  const auto library = sim::ObjectLibrary::LoadDefault();
  RandomDesk desks(options.desk, library, options.seed);
  const auto presets = Presets(options.lighting, desks.world());
  const Vocab vocab(library);
  StagedFolder staged(options.out, "dataset");
  const auto dir = staged.path();
  for (const char* sub : {"images", "depth", "labels", "crops"}) std::filesystem::create_directories(dir / sub);

  nlohmann::json coco_images = nlohmann::json::array(), coco_annotations = nlohmann::json::array(), coco_categories = nlohmann::json::array();
  for (size_t i = 0; i < vocab.classes.size(); ++i) coco_categories.push_back({{"id", int(i) + 1}, {"name", vocab.classes[i]}});
  NpyU8Writer crops(dir / "crops/crops.npy", {perception::kEmbeddedCropChannels, perception::kEmbeddedCropSize, perception::kEmbeddedCropSize});
  std::ofstream crop_lines(dir / "crops/crops.jsonl");
  std::map<std::string, int> crop_counts;
  int annotation_id = 0;
  const auto& desk = desks.world().manifest().desk;
  for (int f = 0; f < options.frames; ++f) {
    const std::string& preset = presets[size_t(f) % presets.size()];
    const Shot shot = desks.Next(preset);
    const std::string stem = Numbered(f);
    cv::Mat bgr, depth_mm;
    cv::cvtColor(shot.frame.rgb, bgr, cv::COLOR_RGB2BGR);
    shot.frame.depth_m.convertTo(depth_mm, CV_16U, 1000.0);
    if (!cv::imwrite((dir / "images" / (stem + ".png")).string(), bgr) || !cv::imwrite((dir / "depth" / (stem + ".png")).string(), depth_mm)) {
      throw std::runtime_error("cannot write the images of frame " + stem + " into " + dir.string());
    }
    coco_images.push_back(CocoImage(f, stem, preset, shot));
    const auto truths = desks.TruthOf(shot);
    const std::string yolo = LabelObjects(truths, shot, vocab, f, desk, annotation_id, coco_annotations);
    sim::WriteTextFile(dir / "labels" / (stem + ".txt"), yolo);
    AppendCrops(shot, truths, desk, f, preset, crops, crop_lines, crop_counts);
    if (progress) progress(f + 1, options.frames, stem);
  }
  crops.Close();
  crop_lines.close();
  if (!crop_lines) throw std::runtime_error("cannot write " + (dir / "crops/crops.jsonl").string());
  std::vector<std::string> head_classes = {"background"};
  head_classes.insert(head_classes.end(), vocab.classes.begin(), vocab.classes.end());
  WriteJson(dir / "crops/vocab.json", {{"class", head_classes}, {"color", vocab.colors}, {"shape", vocab.shapes}, {"material", vocab.materials}});
  WriteJson(dir / "annotations.json", {{"info", {{"description", "HITF-Sim randomized desks"}, {"version", std::string(ToolVersion())}}},
                                       {"images", coco_images}, {"annotations", coco_annotations}, {"categories", coco_categories}});
  std::string names;
  for (const auto& c : vocab.classes) names += c + "\n";
  sim::WriteTextFile(dir / "classes.txt", names);
  const nlohmann::json manifest = {{"seed", options.seed}, {"frames", options.frames}, {"scene", options.desk.scene},
                                   {"lighting", presets}, {"objects_per_frame", {options.desk.min_objects, options.desk.max_objects}},
                                   {"vary_lighting", options.desk.vary_lighting}, {"camera_jitter_m", options.desk.camera_jitter_m},
                                   {"camera_jitter_deg", options.desk.camera_jitter_deg}, {"depth_noise", options.desk.depth_noise},
                                   {"crops", crops.rows()}, {"crops_by_class", crop_counts}, {"annotations", annotation_id},
                                   {"renderer", desks.renderer().description()}, {"tool_version", std::string(ToolVersion())},
                                   {"git_revision", std::string(GitRevision())}};
  WriteJson(dir / "dataset.json", manifest);
  staged.Commit();
  return manifest;
}

// ---------------------------------------------------------------------------------------------
// The recognition study

namespace {

struct Scored {
  std::string lighting, truth_class, predicted_class;  // truth_class "" for a phantom; predicted "" for a miss
  double confidence = 0;
  bool class_right = false;
  std::map<std::string, bool> tag_right;
  double position_error_m = -1;
  double footprint_iou = -1;         // the perceived footprint against the true one (matched detections)
  double footprint_area_ratio = -1;  // perceived area / true area
};


nlohmann::json ScoreLighting(const std::vector<Scored>& rows, const std::vector<double>& times_ms, const std::vector<std::string>& classes,
                             std::vector<std::array<double, 3>>* pr_curve) {
  nlohmann::json out;
  int positives = 0, detections = 0, tp = 0;
  std::map<std::string, std::array<int, 3>> per_class;  // tp, fp, fn
  std::map<std::string, std::array<int, 2>> tags;        // right, seen
  std::vector<double> position_errors, footprint_ious, area_ratios;
  std::vector<std::pair<double, bool>> ranked;  // confidence, true positive
  for (const auto& r : rows) {
    if (!r.truth_class.empty()) ++positives;
    if (!r.predicted_class.empty()) {
      ++detections;
      ranked.emplace_back(r.confidence, r.class_right);
    }
    if (r.class_right) {
      ++tp;
      ++per_class[r.truth_class][0];
    } else {
      if (!r.predicted_class.empty()) ++per_class[r.predicted_class][1];
      if (!r.truth_class.empty()) ++per_class[r.truth_class][2];
    }
    if (!r.truth_class.empty() && !r.predicted_class.empty()) {
      for (const auto& [tag, right] : r.tag_right) {
        tags[tag][0] += right;
        ++tags[tag][1];
      }
      position_errors.push_back(r.position_error_m);
      footprint_ious.push_back(r.footprint_iou);
      area_ratios.push_back(r.footprint_area_ratio);
    }
  }
  auto ratio = [](int a, int b) { return b ? Round4(double(a) / b) : 0.0; };
  out["objects"] = positives;
  out["detections"] = detections;
  out["precision"] = ratio(tp, detections);
  out["recall"] = ratio(tp, positives);
  nlohmann::json pc = nlohmann::json::object();
  for (const auto& c : classes) {
    const auto& [t, fp, fn] = per_class[c];
    if (t + fp + fn == 0) continue;
    pc[c] = {{"precision", ratio(t, t + fp)}, {"recall", ratio(t, t + fn)}, {"tp", t}, {"fp", fp}, {"fn", fn}};
  }
  out["per_class"] = pc;
  for (const auto& [tag, counts] : tags) out["attribute_accuracy"][tag] = ratio(counts[0], counts[1]);
  out["attributes_scored_on"] = "detections matched to an object";
  out["position_error_m"] = {{"median", Round4(Median(position_errors))}, {"p90", Round4(stats::NearestRankQuantile(position_errors, 0.9))}, {"n", position_errors.size()}};
  out["footprint_iou"] = {{"median", Round4(Median(footprint_ious))}, {"p10", Round4(stats::NearestRankQuantile(footprint_ious, 0.1))},
                          {"n", footprint_ious.size()}};
  out["footprint_area_ratio"] = {{"median", Round4(Median(area_ratios))}, {"p90", Round4(stats::NearestRankQuantile(area_ratios, 0.9))}};
  out["perception_ms"] = {{"median", Round4(Median(times_ms))}, {"p90", Round4(stats::NearestRankQuantile(times_ms, 0.9))}, {"frames", times_ms.size()}};
  // the precision-recall curve over the confidence threshold, and its average precision
  std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  int seen_tp = 0;
  double ap = 0, last_recall = 0;
  for (size_t i = 0; i < ranked.size(); ++i) {
    seen_tp += ranked[i].second;
    const double precision = double(seen_tp) / double(i + 1), recall = positives ? double(seen_tp) / positives : 0;
    ap += precision * (recall - last_recall);
    last_recall = recall;
    pr_curve->push_back({ranked[i].first, precision, recall});
  }
  out["average_precision"] = Round4(ap);
  return out;
}

// a frame's detections matched to the objects (each object once, most confident first) and
// scored into `rows`, with the objects missed; counted into `confusion`
void ScoreFrame(const perception::Observation& obs, const std::vector<Truth>& current_truth, const std::string& lighting,
                std::vector<Scored>& rows, std::map<std::string, std::map<std::string, int>>& confusion) {
  std::vector<const perception::Detection*> ranked;
  for (const auto& d : obs.detections) ranked.push_back(&d);
  std::sort(ranked.begin(), ranked.end(), [](auto* a, auto* b) { return a->confidence > b->confidence; });
  std::set<std::string> matched;
  for (const auto* d : ranked) {
    const Truth* best = nullptr;
    double best_dist = 1e9;
    for (const auto& t : current_truth) {
      if (matched.count(t.name) || !t.footprint.Contains(d->position_world_m.head<2>(), 0.01)) continue;
      const double dist = (t.footprint.center_xy_m - d->position_world_m.head<2>()).norm();
      if (dist < best_dist) best = &t, best_dist = dist;
    }
    Scored s;
    s.lighting = lighting;
    s.predicted_class = d->class_name;
    s.confidence = d->confidence;
    if (best) {
      matched.insert(best->name);
      const auto truth = ObjectTruthOf(*best->info);
      s.truth_class = truth.class_name;
      s.class_right = d->class_name == truth.class_name;
      s.tag_right = {{"color", d->tags.count("color") && d->tags.at("color") == truth.color},
                     {"shape", d->tags.count("shape") && d->tags.at("shape") == truth.shape},
                     {"material", d->tags.count("material") && d->tags.at("material") == truth.material}};
      s.position_error_m = best_dist;
      s.footprint_iou = perception::FootprintIoU(d->footprint, best->footprint);
      s.footprint_area_ratio = d->footprint.half_extents_m.prod() / std::max(1e-12, best->footprint.half_extents_m.prod());
      ++confusion[truth.class_name][d->class_name];
    } else {
      ++confusion["(none)"][d->class_name];
    }
    rows.push_back(std::move(s));
  }
  for (const auto& t : current_truth) {
    if (matched.count(t.name) || t.visible_pixels < kMinVisiblePixels) continue;
    Scored s;
    s.lighting = lighting;
    s.truth_class = ObjectTruthOf(*t.info).class_name;
    ++confusion[s.truth_class]["(missed)"];
    rows.push_back(std::move(s));
  }
}

// the confusion matrix as CSV (truth rows, predicted columns) into `dir`/confusion_<lighting>.csv
void WriteConfusion(const std::filesystem::path& dir, const std::string& lighting, const std::vector<std::string>& classes,
                    std::map<std::string, std::map<std::string, int>>& confusion) {
  std::vector<std::string> columns = classes;
  columns.push_back("(missed)");
  std::ofstream cm(dir / ("confusion_" + lighting + ".csv"));
  cm << "truth";
  for (const auto& c : columns) cm << "," << c;
  cm << "\n";
  std::vector<std::string> truth_rows = classes;
  truth_rows.push_back("(none)");
  for (const auto& t : truth_rows) {
    cm << t;
    for (const auto& c : columns) cm << "," << (confusion.count(t) && confusion[t].count(c) ? confusion[t][c] : 0);
    cm << "\n";
  }
  if (!cm) throw std::runtime_error("cannot write the confusion matrix into " + dir.string());
}

}  // namespace

nlohmann::json EvaluatePerception(const PerceptionEvalOptions& options, const ProgressFn& progress) {
  if (options.frames < 1) throw InputError("--frames", "", "must be at least 1");
  if (std::set<std::string>(options.lighting.begin(), options.lighting.end()).size() != options.lighting.size() || options.lighting.empty()) {
    throw InputError("--lighting", "", "must name each preset once");
  }
  const auto library = sim::ObjectLibrary::LoadDefault();
  const Vocab vocab(library);
  std::vector<std::string> classes = vocab.classes;  // as class words ("glasses case")
  for (auto& c : classes) std::replace(c.begin(), c.end(), '_', ' ');
  StagedFolder staged(options.out, "perception-eval");
  nlohmann::json eval = {{"frames_per_lighting", options.frames}, {"seed", options.seed}, {"perception", options.perception},
                         {"scene", options.desk.scene}, {"depth_noise", options.desk.depth_noise},
                         {"desk_camera_size", options.desk.desk_camera_size ? nlohmann::json(*options.desk.desk_camera_size) : nlohmann::json(nullptr)},
                         {"objects_per_frame", {options.desk.min_objects, options.desk.max_objects}},
                         {"matching", "a detection matches the object whose true footprint (grown by 1 cm) holds its position; each object once, most confident first"},
                         {"tool_version", std::string(ToolVersion())}, {"git_revision", std::string(GitRevision())}};
  std::ofstream pr(staged.path() / "pr_curve.csv");
  pr << "lighting,threshold,precision,recall\n";
  const int total = options.frames * int(options.lighting.size());
  int done = 0;
  for (const auto& lighting : options.lighting) {
    // the same desks under every lighting: bright and dim are paired
    RandomDeskOptions desk_options = options.desk;
    desk_options.vary_lighting = false;
    RandomDesk desks(desk_options, library, options.seed);
    Presets({lighting}, desks.world());
    perception::PerceptionSetup setup;
    setup.desk = desks.world().manifest().desk;
    setup.models_dir = options.perception_models;
    setup.onnx = options.onnx_files;
    std::optional<Shot> current;
    std::vector<Truth> current_truth;
    if (perception::PerceptionNeedsGroundTruth(options.perception)) {
      setup.truth = OracleTruthOf(desks.world(), [&] { return perception::TruthFrame{current->frame.labels, current->clean_depth}; });
    }
    auto perception = perception::MakePerception(options.perception, setup);
    std::vector<Scored> rows;
    std::vector<double> times_ms;
    std::map<std::string, std::map<std::string, int>> confusion;  // truth -> predicted ("missed" / "phantom")
    for (int f = 0; f < options.frames; ++f) {
      current = desks.Next(lighting);
      current_truth = desks.TruthOf(*current);
      const auto obs = perception->Observe(PerceptionFrame(current->frame));
      times_ms.push_back(obs.elapsed_ms);
      ScoreFrame(obs, current_truth, lighting, rows, confusion);
      if (progress) progress(++done, total, lighting + " " + Numbered(f));
    }
    std::vector<std::array<double, 3>> curve;
    nlohmann::json scores = ScoreLighting(rows, times_ms, classes, &curve);
    for (const auto& [threshold, precision, recall] : curve) pr << lighting << "," << threshold << "," << precision << "," << recall << "\n";
    scores["confusion"] = confusion;
    eval["lighting"][lighting] = scores;
    WriteConfusion(staged.path(), lighting, classes, confusion);
  }
  pr.close();
  if (!pr) throw std::runtime_error("cannot write pr_curve.csv into " + staged.path().string());
  WriteJson(staged.path() / "eval.json", eval);
  sim::WriteTextFile(staged.path() / "summary.md", PerceptionEvalMarkdown(eval));
  staged.Commit();
  return eval;
}

std::string PerceptionEvalMarkdown(const nlohmann::json& eval) {
  std::string md = "# Recognition study (perception: " + eval.value("perception", std::string()) + ", " +
                   std::to_string(eval.value("frames_per_lighting", 0)) + " randomized desks per lighting)\n\n";
  auto pct = [](const nlohmann::json& v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f", 100 * v.get<double>());
    return std::string(buf);
  };
  auto num = [](double v, const char* fmt) {
    char buf[32];
    std::snprintf(buf, sizeof buf, fmt, v);
    return std::string(buf);
  };
  md += "| lighting | objects | detections | precision % | recall % | AP % | color % | shape % | material % | position error median (cm) | p90 (cm) | footprint IoU median | p10 | area / true median | ms/frame median |\n";
  md += "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [lighting, s] : eval["lighting"].items()) {
    const auto& a = s["attribute_accuracy"];
    md += "| " + lighting + " | " + std::to_string(s["objects"].get<int>()) + " | " + std::to_string(s["detections"].get<int>()) + " | " +
          pct(s["precision"]) + " | " + pct(s["recall"]) + " | " + pct(s["average_precision"]) + " | " +
          (a.contains("color") ? pct(a["color"]) : "-") + " | " + (a.contains("shape") ? pct(a["shape"]) : "-") + " | " +
          (a.contains("material") ? pct(a["material"]) : "-") + " | " + num(100 * s["position_error_m"]["median"].get<double>(), "%.2f") +
          " | " + num(100 * s["position_error_m"]["p90"].get<double>(), "%.2f") + " | " + num(s["footprint_iou"]["median"].get<double>(), "%.2f") +
          " | " + num(s["footprint_iou"]["p10"].get<double>(), "%.2f") + " | " + num(s["footprint_area_ratio"]["median"].get<double>(), "%.2f") +
          " | " + num(s["perception_ms"]["median"].get<double>(), "%.1f") + " |\n";
  }
  md += "\nPer class (precision / recall %, at the operating point):\n\n| class |";
  std::vector<std::string> lightings;
  for (const auto& [lighting, unused] : eval["lighting"].items()) lightings.push_back(lighting), md += " " + lighting + " |";
  md += "\n|---|";
  for (size_t i = 0; i < lightings.size(); ++i) md += "---|";
  md += "\n";
  std::set<std::string> classes;
  for (const auto& l : lightings) {
    for (const auto& [c, unused] : eval["lighting"][l]["per_class"].items()) classes.insert(c);
  }
  for (const auto& c : classes) {
    md += "| " + c + " |";
    for (const auto& l : lightings) {
      const auto& pc = eval["lighting"][l]["per_class"];
      md += pc.contains(c) ? " " + pct(pc[c]["precision"]) + " / " + pct(pc[c]["recall"]) + " |" : " - |";
    }
    md += "\n";
  }
  return md;
}

}  // namespace hitf::harness
