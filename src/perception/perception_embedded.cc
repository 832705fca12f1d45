// The embedded perception: what stands on the desk is found by depth-plane segmentation (the
// height of every pixel above the desk plane), and a small CNN made by the project
// (tools/train_perception, trained on `hitf dataset` renders) names each segment's class (or
// "background": the arm, a hand, a shadowed dropout), colour, shape and material from a 6-channel
// RGB + height + mask crop, run through OpenCV DNN. Positions come from the segment's depth pixels.
#include <algorithm>
#include <chrono>
#include <set>

#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include "common/common.h"
#include "dnn/dnn.h"
#include "perception/internal/backends.h"
#include "perception/internal/desk_vision.h"

namespace hitf::perception::internal {
namespace {

const char* const kHeads[] = {"class", "color", "shape", "material"};

struct Vocab {
  std::map<std::string, std::vector<std::string>> words;  // head -> words in output order
};

Vocab ReadVocab(const std::filesystem::path& path) {
  const nlohmann::json json = ReadJsonFile(path);
  JsonReader root(json, path.string());
  root.RejectUnknownKeys({"class", "color", "shape", "material"});
  Vocab v;
  for (const char* head : kHeads) {
    const nlohmann::json& list = root.Child(head).value();
    if (!list.is_array() || list.empty()) root.Fail(head, "must be a non-empty array of words");
    for (const auto& word : list) {
      if (!word.is_string() || word.get<std::string>().empty()) root.Fail(head, "every entry must be a non-empty string");
      v.words[head].push_back(word.get<std::string>());
    }
  }
  if (v.words["class"][0] != "background") throw InputError(path.string(), "class", "the first class must be \"background\"");
  return v;
}

class EmbeddedPerception : public Perception {
 public:
  EmbeddedPerception(geometry::Desk desk, const std::filesystem::path& dir) : desk_(std::move(desk)) {
    const auto manifest_path = dir / "manifest.json";
    const nlohmann::json manifest = ReadJsonFile(manifest_path);
    JsonReader m(manifest, manifest_path.string());
    const std::string model_file = m.String("model");
    if (!IsSafeFileName(model_file)) throw InputError(manifest_path.string(), "model", std::string(kSafeFileNameRule));
    vocab_ = ReadVocab(dir / "vocab.json");
    const auto model_path = dir / model_file;
    if (!std::filesystem::is_regular_file(model_path)) throw InputError(model_path.string(), "", "no such model file (train one with tools/train_perception)");
    dnn::RequireDigest(model_path, m.String("sha256", ""), manifest_path.string() + ": sha256");
    if (m.Has("input")) {
      const std::vector<double> shape = m.Child("input").Numbers("shape", 4);
      if (shape[1] != kCropChannels || shape[2] != kCropSize || shape[3] != kCropSize) {
        m.Child("input").Fail("shape", "this backend gives crops of N x " + std::to_string(kCropChannels) + " x " + std::to_string(kCropSize) +
                                           " x " + std::to_string(kCropSize));
      }
    }
    try {
      net_ = cv::dnn::readNetFromONNX(model_path.string());
    } catch (const cv::Exception& e) {
      throw InputError(model_path.string(), "", "OpenCV DNN cannot read it: " + OneLine(e.what()));
    }
    net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    // one dry run: a model without the input and outputs named in the manifest's layout, or whose
    // outputs do not match the vocabulary, fails here, not mid-episode
    std::vector<cv::Mat> outs;
    try {
      outs = Forward(cv::Mat(std::vector<int>{1, kCropChannels, kCropSize, kCropSize}, CV_32F, cv::Scalar(0)));
    } catch (const cv::Exception& e) {
      throw InputError(model_path.string(), "", "OpenCV DNN cannot run it on a 1x6x64x64 input \"crop\" with outputs class, color, shape, material: " +
                                                    OneLine(e.what()));
    }
    dnn::RequireFiniteOutputs(outs, model_path);
    for (size_t i = 0; i < outs.size(); ++i) {
      const size_t want = vocab_.words[kHeads[i]].size();
      if (outs[i].total() != want) {
        throw InputError(model_path.string(), kHeads[i], "the model gives " + std::to_string(outs[i].total()) + " outputs; vocab.json lists " + std::to_string(want));
      }
    }
  }

  std::string_view name() const override { return "embedded"; }

  Observation Observe(const RgbdFrame& frame) override {
    const auto start = std::chrono::steady_clock::now();
    Observation obs;
    obs.sim_time_s = frame.sim_time_s;
    const cv::Mat height = HeightAboveDesk(frame, desk_);
    std::vector<Segment> segments;
    for (auto& s : SegmentDesk(frame, desk_, height)) segments.push_back(std::move(s));
    std::vector<Detection> found = Classify(frame, height, segments);
    // one object seen in pieces (a metal band with weak returns, a glass body beside its cap): pieces
    // of one class this close are joined and looked at again as a whole
    if (JoinFragments(found, segments)) found = Classify(frame, height, segments);
    for (auto& d : found) {
      if (!d.class_name.empty()) obs.detections.push_back(std::move(d));
    }
    NameTracks(obs.detections);
    obs.elapsed_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return obs;
  }

 private:
  static constexpr int kJoinGapPx = 10;

  // anchors and classifies every segment (segments that do not anchor are dropped from `segments`);
  // background leaves class_name empty
  std::vector<Detection> Classify(const RgbdFrame& frame, const cv::Mat& height, std::vector<Segment>& segments) {
    std::vector<Detection> found;
    std::vector<Segment> kept;
    for (auto& s : segments) {
      Detection d;
      if (!AnchorOnDesk(frame, desk_, s.box, s.mask, &d)) continue;
      found.push_back(std::move(d));
      kept.push_back(std::move(s));
    }
    segments = std::move(kept);
    if (segments.empty()) return found;
    const int n = int(segments.size());
    cv::Mat blob(std::vector<int>{n, kCropChannels, kCropSize, kCropSize}, CV_32F);
    for (int i = 0; i < n; ++i) MakeCrop(frame, height, segments[size_t(i)], blob.ptr<float>(i));
    const std::vector<cv::Mat> outs = Forward(blob);
    for (int i = 0; i < n; ++i) {
      Detection& d = found[size_t(i)];
      const auto [cls, p] = Top1(outs[0], i);
      if (cls == 0) continue;  // background
      d.class_name = vocab_.words["class"][size_t(cls)];
      std::replace(d.class_name.begin(), d.class_name.end(), '_', ' ');
      d.confidence = p;
      for (size_t h = 1; h < 4; ++h) {
        const auto [k, q] = Top1(outs[h], i);
        d.tags[kHeads[h]] = vocab_.words[kHeads[h]][size_t(k)];
        d.tag_confidence[kHeads[h]] = q;
      }
    }
    return found;
  }

  // joins segments of the same class within kJoinGapPx of each other; true if any were joined
  static bool JoinFragments(const std::vector<Detection>& found, std::vector<Segment>& segments) {
    const size_t n = segments.size();
    std::vector<size_t> group(n);
    for (size_t i = 0; i < n; ++i) group[i] = i;
    auto root = [&](size_t i) {
      while (group[i] != i) i = group[i] = group[group[i]];
      return i;
    };
    bool joined = false;
    for (size_t i = 0; i < n; ++i) {
      for (size_t j = i + 1; j < n; ++j) {
        if (found[i].class_name.empty() || found[i].class_name != found[j].class_name || root(i) == root(j)) continue;
        if (!Near(segments[i], segments[j])) continue;
        group[root(j)] = root(i);
        joined = true;
      }
    }
    if (!joined) return false;
    std::map<size_t, Segment> merged;
    for (size_t i = 0; i < n; ++i) {
      auto [it, fresh] = merged.try_emplace(root(i));
      Segment& m = it->second;
      if (fresh) {
        m = segments[i];
        continue;
      }
      const cv::Rect box = m.box | segments[i].box;
      cv::Mat mask = cv::Mat::zeros(box.size(), CV_8UC1);
      m.mask.copyTo(mask(m.box - box.tl()), m.mask);
      segments[i].mask.copyTo(mask(segments[i].box - box.tl()), segments[i].mask);
      m = {box, mask, m.pixels + segments[i].pixels};
    }
    segments.clear();
    for (auto& [unused, s] : merged) segments.push_back(std::move(s));
    return true;
  }

  // whether two segments' masks come within kJoinGapPx of each other
  static bool Near(const Segment& a, const Segment& b) {
    const cv::Rect grown(a.box.x - kJoinGapPx, a.box.y - kJoinGapPx, a.box.width + 2 * kJoinGapPx, a.box.height + 2 * kJoinGapPx);
    const cv::Rect overlap = grown & b.box;
    if (overlap.empty()) return false;
    cv::Mat a_grown = cv::Mat::zeros(grown.size(), CV_8UC1);
    a.mask.copyTo(a_grown(a.box - grown.tl()));
    cv::dilate(a_grown, a_grown, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * kJoinGapPx + 1, 2 * kJoinGapPx + 1}));
    const cv::Mat both = a_grown(overlap - grown.tl()) & b.mask(overlap - b.box.tl());
    return cv::countNonZero(both) > 0;
  }

  std::vector<cv::Mat> Forward(const cv::Mat& blob) {
    net_.setInput(blob, "crop");
    std::vector<cv::Mat> outs;
    net_.forward(outs, std::vector<cv::String>(std::begin(kHeads), std::end(kHeads)));
    return outs;
  }

  static std::pair<int, double> Top1(const cv::Mat& probs, int row) {
    const int k = int(probs.total() / size_t(probs.size[0]));
    const float* p = probs.ptr<float>() + size_t(row) * k;
    const int best = int(std::max_element(p, p + k) - p);
    return {best, p[best]};
  }

  // a label from what is seen: "white ceramic cup", namesakes numbered. A namesake keeps the number
  // it had in the previous look when it lies within kTrackRadiusM of where it was (so a flickering
  // neighbour does not renumber it); the others take the smallest free numbers, left to right.
  void NameTracks(std::vector<Detection>& detections) {
    std::sort(detections.begin(), detections.end(), [](const Detection& a, const Detection& b) { return a.bbox_px[0] < b.bbox_px[0]; });
    std::map<std::string, std::vector<Detection*>> by_base;
    for (auto& d : detections) by_base[d.tags["color"] + " " + d.tags["material"] + " " + d.class_name].push_back(&d);
    std::map<std::string, Eigen::Vector2d> now;
    for (auto& [base, group] : by_base) {
      std::set<int> taken;
      std::vector<Detection*> unnamed;
      for (Detection* d : group) {
        // the nearest previous namesake not yet taken
        int best = 0;
        double best_dist = kTrackRadiusM;
        for (const auto& [label, xy] : previous_) {
          const int k = NumberOf(label, base);
          if (k == 0 || taken.count(k)) continue;
          const double dist = (xy - d->position_world_m.head<2>()).norm();
          if (dist < best_dist) best = k, best_dist = dist;
        }
        if (best) {
          taken.insert(best);
          d->label = Numbered(base, best);
        } else {
          unnamed.push_back(d);
        }
      }
      int next = 1;
      for (Detection* d : unnamed) {
        while (taken.count(next)) ++next;
        taken.insert(next);
        d->label = Numbered(base, next);
      }
      for (Detection* d : group) now[d->label] = d->position_world_m.head<2>();
    }
    previous_ = std::move(now);
    std::sort(detections.begin(), detections.end(), [](const Detection& a, const Detection& b) { return a.label < b.label; });
  }
  static std::string Numbered(const std::string& base, int k) { return k == 1 ? base : base + " " + std::to_string(k); }
  // k if `label` is Numbered(base, k), else 0
  static int NumberOf(const std::string& label, const std::string& base) {
    if (label == base) return 1;
    if (label.size() <= base.size() + 1 || label.compare(0, base.size() + 1, base + " ") != 0) return 0;
    const std::string rest = label.substr(base.size() + 1);
    if (rest.empty() || rest.size() > 4 || rest.find_first_not_of("0123456789") != std::string::npos) return 0;
    return std::stoi(rest);
  }
  static constexpr double kTrackRadiusM = 0.05;

  geometry::Desk desk_;
  Vocab vocab_;
  cv::dnn::Net net_;
  std::map<std::string, Eigen::Vector2d> previous_;  // the last look's labels and positions
};

}  // namespace

std::unique_ptr<Perception> MakeEmbeddedPerception(const PerceptionSetup& setup) {
  const auto dir = setup.models_dir.empty() ? DataRoot() / "assets/models/perception" : setup.models_dir;
  return std::make_unique<EmbeddedPerception>(setup.desk, dir);
}

}  // namespace hitf::perception::internal
