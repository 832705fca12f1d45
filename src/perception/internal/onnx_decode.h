// The onnx backend's pure parts (private to hitf_perception): YOLOv5's letterbox and output
// decoding, CLIP's preprocessing and zero-shot Top-1 over text embeddings, the text-embeddings file
// and the declared input shape of an ONNX file. No network runs here, so each is testable alone.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

namespace hitf::perception::internal {

/// How an image was letterboxed: letterbox pixel = image pixel * scale + (pad_x, pad_y).
struct Letterbox {
  double scale = 1;
  int pad_x = 0, pad_y = 0;
  int size = 0;
};

/// YOLOv5's letterbox: resizes `rgb` (CV_8UC3) keeping its aspect ratio so that its long side is
/// `size`, and centres it on a size x size CV_8UC3 canvas of (114, 114, 114); fills `lb`.
cv::Mat LetterboxImage(const cv::Mat& rgb, int size, Letterbox* lb);

/// One decoded YOLOv5 box, in the original image's pixels.
struct YoloBox {
  cv::Rect2d box_px;
  int class_id = 0;
  double score = 0;  // objectness x the best class score
};

/// Decodes a YOLOv5 output (CV_32F, 1 x N x (5 + num_classes): cx, cy, w, h in letterbox pixels,
/// objectness, class scores) into boxes of the original image (`image_size`), keeping scores above
/// `score_threshold`, clipped to the image, after class-wise NMS at `nms_iou`; best score first.
/// Throws std::invalid_argument for an output of another shape.
std::vector<YoloBox> DecodeYolov5(const cv::Mat& output, const Letterbox& lb, int num_classes, double score_threshold,
                                  double nms_iou, const cv::Size& image_size);

/// CLIP's preprocessing of an RGB crop (CV_8UC3): bicubic resize of the short side to
/// `resolution`, centre crop, [0, 1], CLIP's mean and std; a 1 x 3 x R x R CV_32F blob, RGB order.
cv::Mat ClipBlob(const cv::Mat& rgb_crop, int resolution);

/// A zero-shot head's Top-1 word and its softmax probability.
struct ZeroShot {
  std::string word;
  double probability = 0;
};

/// CLIP's zero-shot classification: cosine similarity of the L2-normalized embeddings times 100
/// (CLIP's logit scale), softmax over the words, Top-1 (the first on a tie). Throws
/// std::invalid_argument for an empty set or a dimension that differs from the image's.
ZeroShot ZeroShotTop1(const std::vector<float>& image_embedding,
                      const std::vector<std::pair<std::string, std::vector<float>>>& text_embeddings);

/// The text embeddings of the attribute prompts: head (color, shape, material) -> (word, vector),
/// words in the file's key order (sorted), every vector `dim` long.
struct ClipTextEmbeddings {
  std::map<std::string, std::vector<std::pair<std::string, std::vector<float>>>> heads;
  int dim = 0;
};

/// The heads a text-embeddings file must have (and the only ones it may have).
inline const std::vector<std::string> kClipHeads = {"color", "shape", "material"};

/// Reads {"color": {"red": [D numbers], ...}, "shape": {...}, "material": {...}}. InputError naming
/// the file and the field ("color.red") for a missing or unknown head, an empty head, a vector of
/// another length than the first one's, a number that is not a finite float, or an all-zero vector.
ClipTextEmbeddings ReadClipTextEmbeddings(const std::filesystem::path& path);

/// The declared shape of an ONNX model's first graph input that is not an initializer (a symbolic
/// or unknown dimension is -1), read from the protobuf without loading the weights; std::nullopt
/// when the file is not readable as ONNX or declares no shape. OpenCV 4.6 does not expose it.
std::optional<std::vector<int64_t>> OnnxGraphInputShape(const std::filesystem::path& path);

}  // namespace hitf::perception::internal
