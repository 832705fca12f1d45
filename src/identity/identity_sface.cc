// The sface identifier: the paper's face models as the user's ONNX files. YuNet finds the face
// (cv::FaceDetectorYN), SFace embeds its aligned 112 x 112 crop (cv::FaceRecognizerSF) into a
// 128-D feature (the paper says 512; SFace's features have 128 numbers).
//
// The threshold. The paper's tau = 10.734 is DeepFace's default 'euclidean' threshold for SFace:
// the plain L2 distance of the raw, unnormalized 128-D features (DeepFace's SFace thresholds are
// cosine distance 0.593, euclidean 10.734, euclidean_l2 1.055). OpenCV's own
// FaceRecognizerSF::match normalizes the features first and calls two faces the same person at a
// cosine similarity >= 0.363 or a normalized L2 distance <= 1.128 (from OpenCV's SFace benchmark on
// LFW). This backend's default is OpenCV's cosine 0.363; `--identity-metric euclidean
// --identity-threshold 10.734` reproduces the paper's rule. Embed therefore returns the raw
// feature: the euclidean metric needs it as it is, and the cosine and euclidean_l2 metrics
// normalize it themselves (CompareEmbeddings).
//
// The models. OpenCV 4.6's FaceDetectorYN reads YuNet's 2021dec / 2022mar layout: outputs named
// loc (N x 14: box and landmark deltas), conf (N x 2: background, face) and iou (N x 1), one row
// per prior of its own fixed prior boxes (steps 8, 16, 32, 64; min sizes {10, 16, 24}, {32, 48},
// {64, 96}, {128, 192, 256}) for the input's size, which it decodes without checking their sizes.
// YuNet 2023mar (outputs cls_8 ... kps_32) needs OpenCV 4.8 or later. So the detector's outputs
// are checked here, on a plain cv::dnn::Net of the same file, for every frame size this backend
// meets, before FaceDetectorYN decodes them: a model of another layout is an InputError naming
// the file, not a read past the end of an OpenCV buffer.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "dnn/dnn.h"
#include "identity/internal/backends.h"

namespace hitf::identity::internal {
namespace {

namespace fs = std::filesystem;
using dnn::CvReason;

// The options that name each file, for errors.
constexpr const char* kDetectorOption = "--yunet";
constexpr const char* kRecognizerOption = "--sface";

// OpenCV's SFace rule (cosine similarity of the normalized features); see the top of the file.
constexpr MatchOptions kDefaultMatch{Metric::kCosine, 0.363};
// FaceDetectorYN's settings: its own defaults for the score and NMS, and at most 50 faces kept.
constexpr float kScoreThreshold = 0.9f, kNmsThreshold = 0.3f;
constexpr int kTopK = 50;
// The dry run's frame, and the smallest frame YuNet's four prior levels all have a cell in.
const cv::Size kDryRunSize(160, 120);
constexpr int kMinFrameSide = 64;
constexpr int kCropSide = 112;  // FaceRecognizerSF's aligned crop
constexpr int kMaxFeatureDim = 4096;

void RequireFile(const fs::path& path, const char* option, const std::string& what) {
  if (path.empty()) throw InputError(option, "", "the sface identity backend needs " + what);
  dnn::RequireModelFile(path, option, what);
}

// How many priors OpenCV 4.6's FaceDetectorYN makes for an input of `size` (its generatePriors):
// the rows it reads from each of loc, conf and iou.
size_t YunetPriorCount(cv::Size size) {
  const int counts[4] = {3, 2, 2, 3};  // min sizes per cell, for steps 8, 16, 32, 64
  int w = ((size.width + 1) / 2) / 2, h = ((size.height + 1) / 2) / 2;
  size_t n = 0;
  for (int level = 0; level < 4; ++level) {
    w /= 2, h /= 2;
    n += size_t(w) * size_t(h) * size_t(counts[level]);
  }
  return n;
}

std::string ShapeOf(const cv::Mat& m) {
  std::string s;
  for (int i = 0; i < m.dims; ++i) s += (i ? "x" : "") + std::to_string(m.size[i]);
  return s.empty() ? "empty" : s;
}

std::string SizeText(cv::Size size) { return std::to_string(size.width) + "x" + std::to_string(size.height); }

class SfaceIdentifier : public Identifier {
 public:
  explicit SfaceIdentifier(const IdentitySetup& setup) : Identifier(kDefaultMatch, setup) {
    detector_path_ = setup.sface.detector;
    recognizer_path_ = setup.sface.recognizer;
    RequireFile(detector_path_, kDetectorOption, "the YuNet face detector ONNX (face_detection_yunet_2022mar.onnx)");
    RequireFile(recognizer_path_, kRecognizerOption, "the SFace face recognizer ONNX (face_recognition_sface_2021dec.onnx)");

    // the detector: a plain net to check its outputs, then OpenCV's face detector on the same file
    check_net_ = dnn::LoadOnnx(detector_path_, kDetectorOption);
    CheckDetectorOutputs(kDryRunSize);
    try {
      detector_ = cv::FaceDetectorYN::create(detector_path_.string(), "", kDryRunSize, kScoreThreshold, kNmsThreshold, kTopK);
    } catch (const cv::Exception& e) {
      throw InputError(detector_path_.string(), kDetectorOption, "OpenCV's FaceDetectorYN cannot load it: " + CvReason(e));
    } catch (const std::exception& e) {
      throw InputError(detector_path_.string(), kDetectorOption, "OpenCV's FaceDetectorYN cannot load it: " + OneLine(e.what()));
    }
    if (!detector_) throw InputError(detector_path_.string(), kDetectorOption, "OpenCV's FaceDetectorYN loaded nothing from it");
    input_size_ = kDryRunSize;
    try {
      cv::Mat faces;
      detector_->detect(cv::Mat(kDryRunSize, CV_8UC3, cv::Scalar::all(0)), faces);
    } catch (const cv::Exception& e) {
      throw InputError(detector_path_.string(), kDetectorOption,
                       "OpenCV's FaceDetectorYN cannot run it on a " + SizeText(kDryRunSize) + " image: " + CvReason(e));
    }

    // the recognizer
    try {
      recognizer_ = cv::FaceRecognizerSF::create(recognizer_path_.string(), "");
    } catch (const cv::Exception& e) {
      throw InputError(recognizer_path_.string(), kRecognizerOption, "OpenCV cannot load it as an ONNX model: " + CvReason(e));
    } catch (const std::exception& e) {  // the protobuf parser on some malformed files
      throw InputError(recognizer_path_.string(), kRecognizerOption, "OpenCV cannot load it as an ONNX model: " + OneLine(e.what()));
    }
    if (!recognizer_) throw InputError(recognizer_path_.string(), kRecognizerOption, "OpenCV's FaceRecognizerSF loaded nothing from it");
    cv::Mat feature;
    try {
      recognizer_->feature(cv::Mat(kCropSide, kCropSide, CV_8UC3, cv::Scalar::all(0)), feature);
    } catch (const cv::Exception& e) {
      throw InputError(recognizer_path_.string(), kRecognizerOption,
                       "OpenCV's FaceRecognizerSF cannot run it on a 112x112 face crop: " + CvReason(e));
    }
    if (feature.type() != CV_32F || feature.dims != 2 || feature.rows != 1 || feature.cols < 2 || feature.cols > kMaxFeatureDim) {
      throw InputError(recognizer_path_.string(), kRecognizerOption,
                       "the model's output is " + ShapeOf(feature) + "; an SFace recognizer gives 1x128 float32");
    }
    dim_ = size_t(feature.cols);
    model_id_ = "sface:" + recognizer_path_.filename().string() + ":" + dnn::FileFingerprint(recognizer_path_, kRecognizerOption);
  }

  std::string_view name() const override { return "sface"; }
  std::string model_id() const override { return model_id_; }
  size_t embedding_size() const override { return dim_; }

  std::optional<FaceEmbedding> Embed(const FaceFrame& frame) override {
    if (frame.rgb.empty() || frame.rgb.type() != CV_8UC3) throw std::invalid_argument("sface identity: a face frame must be 8-bit RGB");
    if (frame.rgb.cols < kMinFrameSide || frame.rgb.rows < kMinFrameSide) {
      throw std::invalid_argument("sface identity: a face frame must be at least " + std::to_string(kMinFrameSide) + "x" +
                                  std::to_string(kMinFrameSide) + " pixels, got " + SizeText(frame.rgb.size()));
    }
    cv::Mat bgr;  // OpenCV's face models take BGR (FaceRecognizerSF swaps it to RGB for SFace)
    cv::cvtColor(frame.rgb, bgr, cv::COLOR_RGB2BGR);
    if (bgr.size() != input_size_) {
      CheckDetectorOutputs(bgr.size());
      detector_->setInputSize(bgr.size());
      input_size_ = bgr.size();
    }
    cv::Mat faces;
    detector_->detect(bgr, faces);
    if (faces.empty() || faces.cols < 15 || faces.type() != CV_32F) return std::nullopt;
    int best = 0;  // the surest face: the one at the desk, not one in the background
    for (int r = 1; r < faces.rows; ++r) {
      if (faces.at<float>(r, 14) > faces.at<float>(best, 14)) best = r;
    }
    const cv::Mat face = faces.row(best);
    const float* f = face.ptr<float>();
    const double w = bgr.cols, h = bgr.rows;
    FaceEmbedding out;
    out.face.score = f[14];
    out.face.box_px = {std::clamp(double(f[0]), 0.0, w), std::clamp(double(f[1]), 0.0, h), std::clamp(double(f[0]) + f[2], 0.0, w),
                       std::clamp(double(f[1]) + f[3], 0.0, h)};
    cv::Mat aligned, feature;
    recognizer_->alignCrop(bgr, face, aligned);
    recognizer_->feature(aligned, feature);
    if (feature.type() != CV_32F || feature.total() != dim_) {
      throw InputError(recognizer_path_.string(), kRecognizerOption,
                       "gave a " + ShapeOf(feature) + " feature; it gave 1x" + std::to_string(dim_) + " on the dry run");
    }
    const cv::Mat flat = feature.isContinuous() ? feature : feature.clone();
    out.vector.assign(flat.ptr<float>(), flat.ptr<float>() + dim_);  // raw: see the top of the file
    return out;
  }

 private:
  // Runs the detector's net on a black input of `size` and checks it gives FaceDetectorYN's loc,
  // conf and iou with one row per prior, which FaceDetectorYN reads without checking.
  void CheckDetectorOutputs(cv::Size size) {
    static const std::vector<cv::String> kNames = {"loc", "conf", "iou"};
    static const int kWidths[3] = {14, 2, 1};
    for (const auto& name : kNames) {
      if (check_net_.getLayerId(name) < 0) {
        throw InputError(detector_path_.string(), kDetectorOption,
                         "has no output '" + name +
                             "': OpenCV 4.6's FaceDetectorYN reads YuNet 2021dec/2022mar's outputs loc, conf and iou "
                             "(face_detection_yunet_2022mar.onnx; YuNet 2023mar needs OpenCV 4.8)");
      }
    }
    std::vector<cv::Mat> outs;
    try {
      const int dims[4] = {1, 3, size.height, size.width};
      check_net_.setInput(cv::Mat(4, dims, CV_32F, cv::Scalar(0)));
      check_net_.forward(outs, kNames);
    } catch (const cv::Exception& e) {
      throw InputError(detector_path_.string(), kDetectorOption, "OpenCV cannot run it on a " + SizeText(size) + " image: " + CvReason(e));
    }
    const size_t priors = YunetPriorCount(size);
    for (size_t i = 0; i < kNames.size(); ++i) {
      if (i >= outs.size() || outs[i].type() != CV_32F || outs[i].total() != priors * size_t(kWidths[i])) {
        throw InputError(detector_path_.string(), kDetectorOption,
                         "its output " + kNames[i] + " is " + (i < outs.size() ? ShapeOf(outs[i]) : std::string("missing")) + " on a " +
                             SizeText(size) + " image; FaceDetectorYN reads " + std::to_string(priors) + "x" + std::to_string(kWidths[i]) +
                             " float32 there (one row per prior)");
      }
    }
  }

  fs::path detector_path_, recognizer_path_;
  cv::dnn::Net check_net_;
  cv::Ptr<cv::FaceDetectorYN> detector_;
  cv::Ptr<cv::FaceRecognizerSF> recognizer_;
  cv::Size input_size_;
  size_t dim_ = 0;
  std::string model_id_;
};

}  // namespace

std::unique_ptr<Identifier> MakeSfaceIdentifier(const IdentitySetup& setup) { return std::make_unique<SfaceIdentifier>(setup); }

}  // namespace hitf::identity::internal
