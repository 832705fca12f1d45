// The onnx perception backend: the paper's models as the user's files. A YOLOv5 ONNX finds the
// objects and names their class; a CLIP image encoder ONNX embeds each box's crop, and zero-shot
// Top-1 against the text embeddings of attribute prompts gives its colour, shape and material.
// Each box is anchored on the desk through its pixels that stand above the desk plane.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>

#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include "common/common.h"
#include "dnn/dnn.h"
#include "perception/internal/backends.h"
#include "perception/internal/desk_vision.h"
#include "perception/internal/onnx_decode.h"

namespace hitf::perception::internal {
namespace {

namespace fs = std::filesystem;

// The option that names each file, for errors.
constexpr const char* kDetectorOption = "--yolo";
constexpr const char* kClassesOption = "--yolo-classes";
constexpr const char* kClipImageOption = "--clip-image";
constexpr const char* kClipTextOption = "--clip-text";

constexpr int kDefaultDetectorSize = 640;  // YOLOv5's export default
constexpr int kDefaultClipResolution = 224;  // ViT-B/32
constexpr int kMaxInputSize = 4096;
constexpr size_t kMaxClasses = 10000;
constexpr size_t kMaxClassNameBytes = 200;

using dnn::CvReason;

void RequireFile(const fs::path& path, const char* option, const std::string& what) {
  if (path.empty()) throw InputError(option, "", "the onnx perception backend needs " + what);
  dnn::RequireModelFile(path, option, what);
}

cv::dnn::Net LoadNet(const fs::path& path, const char* option) { return dnn::LoadOnnx(path, option); }

// The side S of the model's declared 1x3xSxS input, or `fallback` when it is symbolic or unknown.
int SquareInputSize(const fs::path& path, const char* option, int fallback) {
  const auto shape = OnnxGraphInputShape(path);
  if (!shape) return fallback;
  const auto& d = *shape;
  const auto shape_text = [&] {
    std::string s;
    for (size_t i = 0; i < d.size(); ++i) s += (i ? "x" : "") + (d[i] > 0 ? std::to_string(d[i]) : std::string("?"));
    return s;
  };
  if (d.size() != 4 || (d[1] > 0 && d[1] != 3)) {
    throw InputError(path.string(), option, "the model's input is " + shape_text() + "; expected 1x3xSxS (an RGB image)");
  }
  if (d[2] <= 0 && d[3] <= 0) return fallback;
  const int64_t side = d[2] > 0 ? d[2] : d[3];
  if ((d[2] > 0 && d[3] > 0 && d[2] != d[3]) || side > kMaxInputSize) {
    throw InputError(path.string(), option,
                     "the model's input is " + shape_text() + "; expected a square 1x3xSxS with S <= " + std::to_string(kMaxInputSize));
  }
  return int(side);
}

// Runs the net once on zeros, so a model OpenCV cannot run fails here (naming its file) and not
// in the middle of an episode; returns the output.
cv::Mat DryRun(cv::dnn::Net& net, int size, const fs::path& path, const char* option) {
  const int dims[4] = {1, 3, size, size};
  const cv::Mat blob(4, dims, CV_32F, cv::Scalar(0));
  try {
    net.setInput(blob);
    return net.forward().clone();
  } catch (const cv::Exception& e) {
    throw InputError(path.string(), option,
                     "OpenCV cannot run it on a 1x3x" + std::to_string(size) + "x" + std::to_string(size) + " input: " + CvReason(e));
  }
}

std::string ShapeOf(const cv::Mat& m) {
  std::string s;
  for (int i = 0; i < m.dims; ++i) s += (i ? "x" : "") + std::to_string(m.size[i]);
  return s.empty() ? "empty" : s;
}

std::vector<std::string> ReadClassNames(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), kClassesOption, "cannot open the class names file");
  std::vector<std::string> names;
  std::string line;
  bool too_long = false;
  int number = 0, blank_line = 0;
  while (ReadLineBounded(in, line, 4096, too_long)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto first = line.find_first_not_of(" \t");
    line = first == std::string::npos ? "" : line.substr(first, line.find_last_not_of(" \t") - first + 1);
    const std::string where = "line " + std::to_string(number);
    if (line.empty()) {
      if (!blank_line) blank_line = number;
      continue;
    }
    // a blank line between names would shift every later class id: refused, unlike trailing ones
    if (blank_line) throw InputError(path.string(), "line " + std::to_string(blank_line), "a class name must not be empty");
    if (too_long || line.size() > kMaxClassNameBytes) {
      throw InputError(path.string(), where, "a class name may have at most " + std::to_string(kMaxClassNameBytes) + " bytes");
    }
    if (!IsValidUtf8(line)) throw InputError(path.string(), where, "a class name must be UTF-8 text");
    if (names.size() == kMaxClasses) throw InputError(path.string(), where, "more than " + std::to_string(kMaxClasses) + " class names");
    names.push_back(line);
  }
  if (in.bad()) throw InputError(path.string(), kClassesOption, "read error");
  if (names.empty()) throw InputError(path.string(), kClassesOption, "holds no class names (one a line)");
  return names;
}

class OnnxPerception : public Perception {
 public:
  explicit OnnxPerception(const PerceptionSetup& setup) : desk_(setup.desk) {
    const OnnxModelFiles& files = setup.onnx;
    RequireFile(files.detector, kDetectorOption, "the YOLOv5 detector ONNX");
    RequireFile(files.detector_classes, kClassesOption, "the detector's class names file");
    RequireFile(files.clip_image, kClipImageOption, "the CLIP image encoder ONNX");
    RequireFile(files.clip_text, kClipTextOption, "the CLIP text embeddings JSON");
    if (!(files.score_threshold >= 0 && files.score_threshold < 1)) {
      throw InputError("onnx.score_threshold", "", "must be in [0, 1), got " + std::to_string(files.score_threshold));
    }
    if (!(files.nms_iou > 0 && files.nms_iou <= 1)) throw InputError("onnx.nms_iou", "", "must be in (0, 1], got " + std::to_string(files.nms_iou));
    score_threshold_ = files.score_threshold;
    nms_iou_ = files.nms_iou;

    classes_ = ReadClassNames(files.detector_classes);
    text_ = ReadClipTextEmbeddings(files.clip_text);

    detector_ = LoadNet(files.detector, kDetectorOption);
    detector_size_ = SquareInputSize(files.detector, kDetectorOption, kDefaultDetectorSize);
    const cv::Mat out = DryRun(detector_, detector_size_, files.detector, kDetectorOption);
    if (out.dims != 3 || out.size[0] != 1 || out.size[2] < 6 || out.type() != CV_32F) {
      throw InputError(files.detector.string(), kDetectorOption,
                       "the model's output is " + ShapeOf(out) + "; a YOLOv5 detector gives 1xNx(5+C) float32 (C classes)");
    }
    if (size_t(out.size[2] - 5) != classes_.size()) {
      throw InputError(files.detector_classes.string(), kClassesOption,
                       "lists " + std::to_string(classes_.size()) + " class names, but the detector " + files.detector.string() +
                           " scores " + std::to_string(out.size[2] - 5) + " classes");
    }

    clip_ = LoadNet(files.clip_image, kClipImageOption);
    clip_resolution_ = SquareInputSize(files.clip_image, kClipImageOption, kDefaultClipResolution);
    const cv::Mat embedding = DryRun(clip_, clip_resolution_, files.clip_image, kClipImageOption);
    if (embedding.dims < 2 || embedding.size[0] != 1 || embedding.type() != CV_32F) {
      throw InputError(files.clip_image.string(), kClipImageOption,
                       "the model's output is " + ShapeOf(embedding) + "; a CLIP image encoder gives 1xD float32");
    }
    if (embedding.total() != size_t(text_.dim)) {
      throw InputError(files.clip_text.string(), kClipTextOption,
                       "its embeddings have " + std::to_string(text_.dim) + " numbers, but the image encoder " +
                           files.clip_image.string() + " gives " + std::to_string(embedding.total()));
    }
  }

  std::string_view name() const override { return "onnx"; }

  Observation Observe(const RgbdFrame& frame) override {
    const auto start = std::chrono::steady_clock::now();
    if (frame.rgb.empty() || frame.rgb.type() != CV_8UC3) throw std::invalid_argument("onnx perception: the frame's rgb must be CV_8UC3");
    if (frame.depth_m.type() != CV_32FC1 || frame.depth_m.size() != frame.rgb.size()) {
      throw std::invalid_argument("onnx perception: the frame's depth must be CV_32FC1 of the rgb's size");
    }
    Observation obs;
    obs.sim_time_s = frame.sim_time_s;

    Letterbox lb;
    const cv::Mat letterboxed = LetterboxImage(frame.rgb, detector_size_, &lb);
    // the frame is RGB already, as YOLOv5 wants: no channel swap
    detector_.setInput(cv::dnn::blobFromImage(letterboxed, 1.0 / 255.0, cv::Size(), cv::Scalar(), false, false, CV_32F));
    const cv::Mat out = detector_.forward();
    const std::vector<YoloBox> boxes = DecodeYolov5(out, lb, int(classes_.size()), score_threshold_, nms_iou_, frame.rgb.size());

    const cv::Mat height = HeightAboveDesk(frame, desk_);
    const cv::Rect image(0, 0, frame.rgb.cols, frame.rgb.rows);
    const double min_height_m = SegmentationParams{}.min_height_m;
    struct Found {
      Detection d;
      std::string word;
      double u, v;  // the box centre, for numbering left to right
    };
    std::vector<Found> found;
    for (const YoloBox& b : boxes) {
      const cv::Rect box = cv::Rect(cv::Point(int(std::floor(b.box_px.x)), int(std::floor(b.box_px.y))),
                                    cv::Point(int(std::ceil(b.box_px.br().x)), int(std::ceil(b.box_px.br().y)))) &
                           image;
      if (box.empty()) continue;
      Found f;
      f.word = classes_[size_t(b.class_id)];
      f.u = b.box_px.x + b.box_px.width / 2;
      f.v = b.box_px.y + b.box_px.height / 2;
      Detection& d = f.d;
      d.class_name = f.word;
      std::replace(d.class_name.begin(), d.class_name.end(), '_', ' ');
      d.confidence = b.score;

      clip_.setInput(ClipBlob(frame.rgb(box), clip_resolution_));
      const cv::Mat e = clip_.forward();
      const float* ep = e.ptr<float>();
      const std::vector<float> embedding(ep, ep + e.total());
      for (const auto& [head, words] : text_.heads) {
        const ZeroShot z = ZeroShotTop1(embedding, words);
        d.tags[head] = z.word;
        d.tag_confidence[head] = z.probability;
      }

      // the box's pixels that stand on the desk; when none does (a flat object), every pixel of
      // the box that lies over the desk (no return and off the desk left out)
      cv::Mat mask = cv::Mat::zeros(box.size(), CV_8UC1);
      for (int r = 0; r < box.height; ++r) {
        const float* h = height.ptr<float>(box.y + r) + box.x;
        for (int c = 0; c < box.width; ++c) mask.at<uchar>(r, c) = std::isfinite(h[c]) && h[c] > min_height_m ? 255 : 0;
      }
      if (cv::countNonZero(mask) == 0) {
        for (int r = 0; r < box.height; ++r) {
          const float* h = height.ptr<float>(box.y + r) + box.x;
          for (int c = 0; c < box.width; ++c) mask.at<uchar>(r, c) = std::isfinite(h[c]) ? 255 : 0;
        }
      }
      if (!AnchorOnDesk(frame, desk_, box, mask, &d)) continue;
      found.push_back(std::move(f));
    }

    // labels: the class word, then "word 2", "word 3" for repeats, left to right in the image
    std::stable_sort(found.begin(), found.end(), [](const Found& a, const Found& b) { return a.u != b.u ? a.u < b.u : a.v < b.v; });
    std::map<std::string, int> seen;
    for (Found& f : found) {
      const int n = ++seen[f.d.class_name];
      f.d.label = n == 1 ? f.d.class_name : f.d.class_name + " " + std::to_string(n);
      obs.detections.push_back(std::move(f.d));
    }
    std::sort(obs.detections.begin(), obs.detections.end(), [](const Detection& a, const Detection& b) { return a.label < b.label; });
    obs.elapsed_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return obs;
  }

 private:
  geometry::Desk desk_;
  std::vector<std::string> classes_;
  ClipTextEmbeddings text_;
  cv::dnn::Net detector_, clip_;
  int detector_size_ = kDefaultDetectorSize, clip_resolution_ = kDefaultClipResolution;
  double score_threshold_ = 0.25, nms_iou_ = 0.45;
};

}  // namespace

std::unique_ptr<Perception> MakeOnnxPerception(const PerceptionSetup& setup) { return std::make_unique<OnnxPerception>(setup); }

}  // namespace hitf::perception::internal
