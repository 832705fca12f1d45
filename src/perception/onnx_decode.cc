#include "perception/internal/onnx_decode.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <stdexcept>

#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include "common/common.h"

namespace hitf::perception::internal {
namespace {

std::string ShapeText(const cv::Mat& m) {
  if (m.dims <= 0 || m.empty()) return "empty";
  std::string s;
  for (int i = 0; i < m.dims; ++i) s += (i ? "x" : "") + std::to_string(m.size[i]);
  return s;
}

// A protobuf wire-format reader over a file, seeking past what it skips (an ONNX file's weights).
class ProtoReader {
 public:
  explicit ProtoReader(std::istream& in) : in_(in) {}
  int64_t pos() const { return pos_; }
  bool Varint(uint64_t* v) {
    *v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      const int c = in_.get();
      if (c == EOF) return false;
      ++pos_;
      *v |= uint64_t(c & 0x7f) << shift;
      if (!(c & 0x80)) return true;
    }
    return false;
  }
  // The next field's number and wire type; false at `end` or on malformed input.
  bool Next(int64_t end, uint64_t* field, int* wire) {
    uint64_t tag = 0;
    if (pos_ >= end || !Varint(&tag)) return false;
    *field = tag >> 3;
    *wire = int(tag & 7);
    return true;
  }
  // The length of a length-delimited field that must end by `end`.
  bool Length(int64_t end, int64_t* len) {
    uint64_t v = 0;
    if (!Varint(&v) || v > uint64_t(end - pos_)) return false;
    *len = int64_t(v);
    return true;
  }
  bool Seek(int64_t to) {
    in_.seekg(to);
    pos_ = to;
    return bool(in_);
  }
  bool Skip(int wire, int64_t end) {
    uint64_t v = 0;
    int64_t len = 0;
    switch (wire) {
      case 0: return Varint(&v);
      case 1: return pos_ + 8 <= end && Seek(pos_ + 8);
      case 2: return Length(end, &len) && Seek(pos_ + len);
      case 5: return pos_ + 4 <= end && Seek(pos_ + 4);
      default: return false;  // groups: not in ONNX
    }
  }
  bool String(int64_t end, std::string* s, int64_t max_len) {
    int64_t len = 0;
    if (!Length(end, &len) || len > max_len) return false;
    s->resize(size_t(len));
    in_.read(s->data(), len);
    pos_ += len;
    return bool(in_);
  }

 private:
  std::istream& in_;
  int64_t pos_ = 0;
};

struct GraphInput {
  std::string name;
  std::optional<std::vector<int64_t>> shape;
};

// ONNX field numbers: ModelProto.graph 7; GraphProto.initializer 5, .input 11; TensorProto.name 8;
// ValueInfoProto.name 1, .type 2; TypeProto.tensor_type 1; Tensor.shape 2; TensorShapeProto.dim 1;
// Dimension.dim_value 1 (dim_param 2).
bool ReadShape(ProtoReader& r, int64_t end, std::vector<int64_t>* dims) {
  uint64_t field = 0;
  int wire = 0;
  while (r.Next(end, &field, &wire)) {
    int64_t len = 0;
    if (field != 1 || wire != 2) {
      if (!r.Skip(wire, end)) return false;
      continue;
    }
    if (!r.Length(end, &len)) return false;
    const int64_t dim_end = r.pos() + len;
    int64_t value = -1;
    uint64_t f = 0, v = 0;
    int w = 0;
    while (r.Next(dim_end, &f, &w)) {
      if (f == 1 && w == 0) {
        if (!r.Varint(&v)) return false;
        value = int64_t(v) > 0 ? int64_t(v) : -1;
      } else if (!r.Skip(w, dim_end)) {
        return false;
      }
    }
    if (r.pos() != dim_end) return false;
    dims->push_back(value);
  }
  return r.pos() == end;
}

// Walks into nested length-delimited fields by number (`path`) and calls `at` on the innermost.
template <typename F>
bool Descend(ProtoReader& r, int64_t end, const std::vector<uint64_t>& path, size_t depth, F&& at) {
  if (depth == path.size()) return at(end);
  uint64_t field = 0;
  int wire = 0;
  while (r.Next(end, &field, &wire)) {
    if (field == path[depth] && wire == 2) {
      int64_t len = 0;
      if (!r.Length(end, &len)) return false;
      const int64_t sub_end = r.pos() + len;
      if (!Descend(r, sub_end, path, depth + 1, at) || !r.Seek(sub_end)) return false;
    } else if (!r.Skip(wire, end)) {
      return false;
    }
  }
  return r.pos() == end;
}

}  // namespace

cv::Mat LetterboxImage(const cv::Mat& rgb, int size, Letterbox* lb) {
  if (rgb.empty() || rgb.type() != CV_8UC3) throw std::invalid_argument("LetterboxImage: expected a CV_8UC3 image");
  if (size < 1) throw std::invalid_argument("LetterboxImage: size must be positive");
  const double scale = std::min(double(size) / rgb.cols, double(size) / rgb.rows);
  const int w = std::clamp(int(std::lround(rgb.cols * scale)), 1, size);
  const int h = std::clamp(int(std::lround(rgb.rows * scale)), 1, size);
  // YOLOv5 rounds the two halves of an odd padding as round(d - 0.1) before, round(d + 0.1) after
  lb->scale = scale;
  lb->pad_x = int(std::lround((size - w) / 2.0 - 0.1));
  lb->pad_y = int(std::lround((size - h) / 2.0 - 0.1));
  lb->size = size;
  cv::Mat out(size, size, CV_8UC3, cv::Scalar(114, 114, 114));
  cv::Mat resized;
  if (w == rgb.cols && h == rgb.rows) {
    resized = rgb;
  } else {
    cv::resize(rgb, resized, cv::Size(w, h), 0, 0, cv::INTER_LINEAR);
  }
  resized.copyTo(out(cv::Rect(lb->pad_x, lb->pad_y, w, h)));
  return out;
}

std::vector<YoloBox> DecodeYolov5(const cv::Mat& output, const Letterbox& lb, int num_classes, double score_threshold,
                                  double nms_iou, const cv::Size& image_size) {
  const int k = 5 + num_classes;
  if (num_classes < 1 || output.dims != 3 || output.size[0] != 1 || output.size[2] != k || output.type() != CV_32F) {
    throw std::invalid_argument("YOLOv5 output has shape " + ShapeText(output) + (output.type() == CV_32F ? "" : " (not float32)") +
                                "; expected 1xNx" + std::to_string(k) + " float32 (5 + " + std::to_string(num_classes) +
                                " classes)");
  }
  if (lb.scale <= 0) throw std::invalid_argument("DecodeYolov5: the letterbox scale must be positive");
  const cv::Mat rows = output.isContinuous() ? output : output.clone();
  const float* data = rows.ptr<float>();
  std::map<int, std::vector<cv::Rect2d>> boxes;
  std::map<int, std::vector<float>> scores;
  for (int i = 0; i < output.size[1]; ++i) {
    const float* r = data + size_t(i) * size_t(k);
    const float* best = std::max_element(r + 5, r + k);
    const double score = double(r[4]) * double(*best);
    if (!(score > score_threshold) || !std::isfinite(score)) continue;
    // undo the padding and the scale, then clip to the image
    const double x0 = std::clamp((r[0] - r[2] / 2.0 - lb.pad_x) / lb.scale, 0.0, double(image_size.width));
    const double x1 = std::clamp((r[0] + r[2] / 2.0 - lb.pad_x) / lb.scale, 0.0, double(image_size.width));
    const double y0 = std::clamp((r[1] - r[3] / 2.0 - lb.pad_y) / lb.scale, 0.0, double(image_size.height));
    const double y1 = std::clamp((r[1] + r[3] / 2.0 - lb.pad_y) / lb.scale, 0.0, double(image_size.height));
    if (!(x1 > x0) || !(y1 > y0)) continue;  // wholly in the padding (or NaN)
    const int c = int(best - (r + 5));
    boxes[c].emplace_back(x0, y0, x1 - x0, y1 - y0);
    scores[c].push_back(float(score));
  }
  std::vector<YoloBox> out;
  for (const auto& [c, class_boxes] : boxes) {
    std::vector<int> keep;
    cv::dnn::NMSBoxes(class_boxes, scores[c], float(score_threshold), float(nms_iou), keep);
    for (int i : keep) out.push_back({class_boxes[size_t(i)], c, double(scores[c][size_t(i)])});
  }
  std::stable_sort(out.begin(), out.end(), [](const YoloBox& a, const YoloBox& b) { return a.score > b.score; });
  return out;
}

cv::Mat ClipBlob(const cv::Mat& rgb_crop, int resolution) {
  if (rgb_crop.empty() || rgb_crop.type() != CV_8UC3) throw std::invalid_argument("ClipBlob: expected a CV_8UC3 crop");
  if (resolution < 1) throw std::invalid_argument("ClipBlob: resolution must be positive");
  // torchvision's Resize(R): the short side becomes R, the long side int(R * long / short)
  const int w = rgb_crop.cols, h = rgb_crop.rows;
  const cv::Size size = w <= h ? cv::Size(resolution, std::max(resolution, int(int64_t(resolution) * h / w)))
                               : cv::Size(std::max(resolution, int(int64_t(resolution) * w / h)), resolution);
  cv::Mat resized;
  cv::resize(rgb_crop, resized, size, 0, 0, cv::INTER_CUBIC);
  const int top = int(std::lround((size.height - resolution) / 2.0));
  const int left = int(std::lround((size.width - resolution) / 2.0));
  const cv::Mat crop = resized(cv::Rect(left, top, resolution, resolution));
  static constexpr float kMean[3] = {0.48145466f, 0.4578275f, 0.40821073f};
  static constexpr float kStd[3] = {0.26862954f, 0.26130258f, 0.27577711f};
  const int dims[4] = {1, 3, resolution, resolution};
  cv::Mat blob(4, dims, CV_32F);
  float* out = blob.ptr<float>();
  const size_t plane = size_t(resolution) * size_t(resolution);
  for (int v = 0; v < resolution; ++v) {
    const cv::Vec3b* row = crop.ptr<cv::Vec3b>(v);
    for (int u = 0; u < resolution; ++u) {
      for (int c = 0; c < 3; ++c) {
        out[size_t(c) * plane + size_t(v) * size_t(resolution) + size_t(u)] = (row[u][c] / 255.0f - kMean[c]) / kStd[c];
      }
    }
  }
  return blob;
}

ZeroShot ZeroShotTop1(const std::vector<float>& image_embedding,
                      const std::vector<std::pair<std::string, std::vector<float>>>& text_embeddings) {
  if (image_embedding.empty() || text_embeddings.empty()) throw std::invalid_argument("ZeroShotTop1: empty embeddings");
  const auto norm = [](const std::vector<float>& v) {
    double s = 0;
    for (float x : v) s += double(x) * double(x);
    return std::sqrt(s);
  };
  const double image_norm = norm(image_embedding);
  std::vector<double> logits;
  for (const auto& [word, text] : text_embeddings) {
    if (text.size() != image_embedding.size()) {
      throw std::invalid_argument("ZeroShotTop1: the text embedding of '" + word + "' has " + std::to_string(text.size()) +
                                  " numbers, the image embedding " + std::to_string(image_embedding.size()));
    }
    const double text_norm = norm(text);
    double dot = 0;
    for (size_t i = 0; i < text.size(); ++i) dot += double(text[i]) * double(image_embedding[i]);
    logits.push_back(image_norm > 0 && text_norm > 0 ? 100.0 * dot / (image_norm * text_norm) : 0.0);
  }
  const size_t best = size_t(std::max_element(logits.begin(), logits.end()) - logits.begin());
  double sum = 0;
  for (double l : logits) sum += std::exp(l - logits[best]);
  return {text_embeddings[best].first, 1.0 / sum};
}

ClipTextEmbeddings ReadClipTextEmbeddings(const std::filesystem::path& path) {
  const nlohmann::json root = ReadJsonFile(path);
  const JsonReader reader(root, path.string());
  reader.RejectUnknownKeys({"color", "shape", "material"});
  ClipTextEmbeddings out;
  for (const auto& head : kClipHeads) {
    const JsonReader words = reader.Child(head);
    if (!words.value().is_object()) throw InputError(path.string(), head, "expected an object of word: [numbers]");
    if (words.value().empty()) throw InputError(path.string(), head, "holds no words");
    auto& list = out.heads[head];
    for (const auto& [word, unused] : words.value().items()) {
      if (word.empty()) words.Fail(word, "a word must not be empty");
      const std::vector<double> numbers = words.Numbers(word);
      if (out.dim == 0) {
        if (numbers.empty()) words.Fail(word, "holds no numbers");
        out.dim = int(numbers.size());
      } else if (numbers.size() != size_t(out.dim)) {
        words.Fail(word, "expected " + std::to_string(out.dim) + " numbers (as the first vector), got " +
                             std::to_string(numbers.size()));
      }
      std::vector<float> v;
      bool nonzero = false;
      for (double x : numbers) {
        if (!std::isfinite(float(x))) words.Fail(word, "holds a number that is not a finite 32-bit float");
        v.push_back(float(x));
        nonzero = nonzero || v.back() != 0;
      }
      if (!nonzero) words.Fail(word, "is all zeros (it has no direction to compare)");
      list.emplace_back(word, std::move(v));
    }
  }
  return out;
}

std::optional<std::vector<int64_t>> OnnxGraphInputShape(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  in.seekg(0, std::ios::end);
  const int64_t size = int64_t(in.tellg());
  in.seekg(0);
  if (size <= 0) return std::nullopt;
  ProtoReader r(in);
  std::set<std::string> initializers;
  std::vector<GraphInput> inputs;
  constexpr int64_t kMaxName = 4096;
  const bool ok = Descend(r, size, {7}, 0, [&](int64_t graph_end) {
    uint64_t field = 0;
    int wire = 0;
    while (r.Next(graph_end, &field, &wire)) {
      if (wire != 2 || (field != 5 && field != 11)) {
        if (!r.Skip(wire, graph_end)) return false;
        continue;
      }
      int64_t len = 0;
      if (!r.Length(graph_end, &len)) return false;
      const int64_t end = r.pos() + len;
      uint64_t f = 0;
      int w = 0;
      if (field == 5) {  // an initializer: its name only (field 8 comes before raw_data, 9)
        while (r.Next(end, &f, &w)) {
          if (f == 8 && w == 2) {
            std::string name;
            if (!r.String(end, &name, kMaxName)) return false;
            initializers.insert(name);
            break;
          }
          if (!r.Skip(w, end)) return false;
        }
      } else {  // an input: its name and its tensor type's shape
        GraphInput input;
        while (r.Next(end, &f, &w)) {
          if (f == 1 && w == 2) {
            if (!r.String(end, &input.name, kMaxName)) return false;
          } else if (f == 2 && w == 2) {
            int64_t type_len = 0;
            if (!r.Length(end, &type_len)) return false;
            const int64_t type_end = r.pos() + type_len;
            const bool read = Descend(r, type_end, {1, 2}, 0, [&](int64_t shape_end) {
              std::vector<int64_t> dims;
              if (!ReadShape(r, shape_end, &dims)) return false;
              input.shape = std::move(dims);
              return true;
            });
            if (!read || !r.Seek(type_end)) return false;
          } else if (!r.Skip(w, end)) {
            return false;
          }
        }
        inputs.push_back(std::move(input));
      }
      if (!r.Seek(end)) return false;
    }
    return r.pos() == graph_end;
  });
  if (!ok) return std::nullopt;
  for (const auto& input : inputs) {
    if (!initializers.count(input.name)) return input.shape;
  }
  return std::nullopt;
}

}  // namespace hitf::perception::internal
