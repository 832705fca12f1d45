// Height above the desk plane, depth-plane segmentation, anchoring and the CNN's crop tensor.
#include "perception/internal/desk_vision.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

namespace hitf::perception::internal {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

void CheckFrame(const RgbdFrame& frame) {
  if (frame.depth_m.empty() || frame.depth_m.type() != CV_32FC1) throw std::invalid_argument("perception: the frame has no CV_32FC1 depth image");
  if (!frame.rgb.empty() && (frame.rgb.type() != CV_8UC3 || frame.rgb.size() != frame.depth_m.size())) {
    throw std::invalid_argument("perception: the frame's RGB image is not CV_8UC3 of the depth image's size");
  }
  if (frame.camera.intrinsics.width != frame.depth_m.cols || frame.camera.intrinsics.height != frame.depth_m.rows) {
    throw std::invalid_argument("perception: the frame's intrinsics do not match its image size");
  }
}

// the desk top's corners projected into the image (fewer than 4 if some lie behind the camera)
std::vector<cv::Point> DeskCorners(const RgbdFrame& frame, const geometry::Desk& desk) {
  const auto& k = frame.camera.intrinsics;
  const Eigen::Isometry3d T_cam_world = frame.camera.T_world_cam.inverse();
  std::vector<cv::Point> corners;
  for (const auto& [sx, sy] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
    const Eigen::Vector3d p_world(desk.center_xy_m.x() + sx * desk.size_xy_m.x() / 2, desk.center_xy_m.y() + sy * desk.size_xy_m.y() / 2, desk.top_z_m);
    const Eigen::Vector3d p_cam = T_cam_world * p_world;
    if (p_cam.z() <= 0) continue;
    const Eigen::Vector2d uv = geometry::Project(k, p_cam);
    corners.emplace_back(int(std::lround(uv.x())), int(std::lround(uv.y())));
  }
  return corners;
}

// the desk top's outline in the image (255 inside)
cv::Mat DeskOutline(const RgbdFrame& frame, const geometry::Desk& desk) {
  const auto corners = DeskCorners(frame, desk);
  cv::Mat outline = cv::Mat::zeros(frame.depth_m.size(), CV_8UC1);
  if (corners.size() == 4) cv::fillConvexPoly(outline, corners, cv::Scalar(255));
  return outline;
}

// where the desk top can be in the image: its corners' bounding box, grown by 3 px (the whole image
// when a corner lies behind the camera); tall objects at the desk's edge lean out of it only past
// the desk's edge, where they are off the desk anyway
cv::Rect DeskBounds(const RgbdFrame& frame, const geometry::Desk& desk) {
  const cv::Rect image(0, 0, frame.depth_m.cols, frame.depth_m.rows);
  const auto corners = DeskCorners(frame, desk);
  if (corners.size() < 4) return image;
  cv::Rect r = cv::boundingRect(corners);
  return cv::Rect(r.x - 3, r.y - 3, r.width + 6, r.height + 6) & image;
}

}  // namespace

cv::Mat HeightAboveDesk(const RgbdFrame& frame, const geometry::Desk& desk) {
  CheckFrame(frame);
  // the median keeps edges and drops per-pixel noise. Pixels without a return take part once as
  // "near" and once as "far", and the two medians are averaged, so dropouts (25 % on metal) bias the
  // depth neither way; a neighbourhood of mostly dropouts (glass) stays without a return
  // (in 16-bit units of 0.1 mm, where OpenCV's median is fast; 65535 is "far")
  // Only the desk's part of the image is looked at; the rest is off the desk (-infinity).
  constexpr float kUnitsPerM = 10000.f;
  constexpr uint16_t kFar = 65535;
  const cv::Rect roi = DeskBounds(frame, desk);
  cv::Mat height(frame.depth_m.size(), CV_32FC1, cv::Scalar(-std::numeric_limits<float>::infinity()));
  if (roi.empty()) return height;
  cv::Mat near_median, far_median;
  frame.depth_m(roi).convertTo(near_median, CV_16U, kUnitsPerM);  // no return stays 0 ("near")
  far_median = near_median.clone();
  far_median.setTo(kFar, near_median == 0);
  cv::medianBlur(near_median, near_median, 5);
  cv::medianBlur(far_median, far_median, 5);
  cv::Mat depth(roi.size(), CV_32FC1);
  cv::parallel_for_(cv::Range(0, depth.rows), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      const uint16_t *n = near_median.ptr<uint16_t>(v), *f = far_median.ptr<uint16_t>(v);
      float* d = depth.ptr<float>(v);
      for (int u = 0; u < depth.cols; ++u) {
        const bool near_ok = n[u] > 0, far_ok = f[u] < kFar;
        d[u] = (near_ok && far_ok ? 0.5f * (float(n[u]) + float(f[u])) : near_ok ? float(n[u]) : far_ok ? float(f[u]) : 0.f) / kUnitsPerM;
      }
    }
  });
  // a pixel's world point is t + z * (R * ray(u, v)), and R * ray splits into a column and a row term
  const auto& k = frame.camera.intrinsics;
  const Eigen::Matrix3d R = frame.camera.T_world_cam.linear();
  const Eigen::Vector3d t = frame.camera.T_world_cam.translation();
  std::vector<Eigen::Vector3d> column_term(size_t(depth.cols));
  for (int c = 0; c < depth.cols; ++c) column_term[size_t(c)] = R.col(0) * ((roi.x + c - k.cx) / k.fx);
  cv::parallel_for_(cv::Range(0, depth.rows), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      const Eigen::Vector3d row_term = R.col(1) * ((roi.y + v - k.cy) / k.fy) + R.col(2);
      const float* z = depth.ptr<float>(v);
      float* h = height.ptr<float>(roi.y + v) + roi.x;
      for (int u = 0; u < depth.cols; ++u) {
        if (!(z[u] > 0)) {
          h[u] = kNaN;
          continue;
        }
        const Eigen::Vector3d p = t + double(z[u]) * (column_term[size_t(u)] + row_term);
        h[u] = desk.Contains(p.x(), p.y()) ? float(p.z() - desk.top_z_m) : -std::numeric_limits<float>::infinity();
      }
    }
  });
  return height;
}

namespace {


// pixel masks of a height image (OpenCV's comparisons do not see NaN, so they are made here)
struct HeightMasks {
  cv::Mat raised, no_return, low;  // CV_8UC1: above `min_height`; NaN (no return); finite and below `cap`
};
HeightMasks MasksOf(const cv::Mat& height_m, float min_height, float cap) {
  HeightMasks m{cv::Mat::zeros(height_m.size(), CV_8UC1), cv::Mat::zeros(height_m.size(), CV_8UC1), cv::Mat::zeros(height_m.size(), CV_8UC1)};
  cv::parallel_for_(cv::Range(0, height_m.rows), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      const float* h = height_m.ptr<float>(v);
      uchar *raised = m.raised.ptr<uchar>(v), *none = m.no_return.ptr<uchar>(v), *low = m.low.ptr<uchar>(v);
      for (int u = 0; u < height_m.cols; ++u) {
        if (std::isnan(h[u])) none[u] = 255;
        else if (std::isfinite(h[u])) raised[u] = h[u] > min_height ? 255 : 0, low[u] = h[u] < cap ? 255 : 0;
      }
    }
  });
  return m;
}

// the mean of the heights where `valid` over a `size` box; -1 where valid pixels fill less than half of it
cv::Mat MeanWhere(const cv::Mat& height_m, const cv::Mat& valid, int size) {
  cv::Mat values = cv::Mat::zeros(height_m.size(), CV_32FC1), weights;
  height_m.copyTo(values, valid);
  valid.convertTo(weights, CV_32FC1, 1.0 / 255);
  cv::boxFilter(values, values, -1, {size, size}, {-1, -1}, false);
  cv::boxFilter(weights, weights, -1, {size, size}, {-1, -1}, false);
  cv::Mat mean = values / cv::max(weights, 1e-6);
  mean.setTo(-1.f, weights < 0.5f * size * size);
  return mean;
}

// pixels whose colour differs from the desk's around them (the mean over a box of the pixels that
// are neither foreground nor off the desk), relative to the desk's brightness so that dim light
// counts the same
cv::Mat ColourUnlikeDesk(const cv::Mat& rgb, const cv::Mat& fg, const cv::Mat& outline, const SegmentationParams& params) {
  if (rgb.empty()) return cv::Mat::zeros(fg.size(), CV_8UC1);
  // the desk's colour varies slowly: it is estimated at a quarter of the resolution
  const cv::Size small(rgb.cols / 4, rgb.rows / 4);
  cv::Mat desk_like = outline & ~fg, weights;
  cv::Mat sum = cv::Mat::zeros(rgb.size(), CV_8UC3);
  rgb.copyTo(sum, desk_like);
  cv::resize(sum, sum, small, 0, 0, cv::INTER_AREA);
  cv::resize(desk_like, weights, small, 0, 0, cv::INTER_AREA);
  sum.convertTo(sum, CV_32FC3);
  weights.convertTo(weights, CV_32FC1, 1.0 / 255);
  const int box = std::max(3, params.colour_box_px / 4) | 1;
  cv::boxFilter(sum, sum, -1, {box, box}, {-1, -1}, false);
  cv::boxFilter(weights, weights, -1, {box, box}, {-1, -1}, false);
  // sums and weights are brought back to full size apart and divided there, so no pixel mixes
  // desk colour with "no desk here"
  cv::resize(sum, sum, rgb.size(), 0, 0, cv::INTER_LINEAR);
  cv::resize(weights, weights, rgb.size(), 0, 0, cv::INTER_LINEAR);
  cv::Mat out = cv::Mat::zeros(fg.size(), CV_8UC1);
  cv::parallel_for_(cv::Range(0, rgb.rows), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      const cv::Vec3b* p = rgb.ptr<cv::Vec3b>(v);
      const cv::Vec3f* s = sum.ptr<cv::Vec3f>(v);
      const float* w = weights.ptr<float>(v);
      const uchar* inside = outline.ptr<uchar>(v);
      uchar* o = out.ptr<uchar>(v);
      for (int u = 0; u < rgb.cols; ++u) {
        if (!inside[u] || w[u] < 0.5f) continue;  // off the desk, or too little desk nearby to compare with
        const cv::Vec3f d = s[u] / w[u];
        const float diff = std::abs(p[u][0] - d[0]) + std::abs(p[u][1] - d[1]) + std::abs(p[u][2] - d[2]);
        o[u] = diff > float(params.colour_contrast) * (d[0] + d[1] + d[2] + 30.f) ? 255 : 0;
      }
    }
  });
  cv::morphologyEx(out, out, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_RECT, {2, 2}));
  return out;
}

}  // namespace

std::vector<Segment> SegmentDesk(const RgbdFrame& frame, const geometry::Desk& desk, const cv::Mat& height_m, const SegmentationParams& params) {
  CheckFrame(frame);
  const cv::Mat outline = DeskOutline(frame, desk);
  const HeightMasks masks = MasksOf(height_m, float(params.min_height_m), float(params.flat_cap_m));
  // things standing up: above the plane in the median-filtered depth
  cv::Mat fg = masks.raised.clone();
  // flat things (keys, a ruler): the mean over a box of the low pixels alone, so that a tall
  // neighbour does not raise the desk beside it
  fg |= (MeanWhere(height_m, masks.low, params.flat_box_px) > float(params.flat_height_m)) & masks.low;
  // no return over the desk (the median leaves whole blobs, not edge dropouts): glass, shiny metal
  fg |= masks.no_return;
  fg &= outline;
  cv::morphologyEx(fg, fg, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_RECT, {params.open_px, params.open_px}));
  // colour: pixels unlike the desk around them join the depth segments they touch, which completes
  // what depth sees only in part (a thin metal handle under the camera's noise)
  cv::Mat colour = ColourUnlikeDesk(frame.rgb, fg, outline, params);
  cv::Mat depth_fg = fg.clone();
  fg |= colour;
  // one object's parts (a glass body without returns beside its cap, a bowl's rim) join up
  cv::morphologyEx(fg, fg, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {params.join_px, params.join_px}));
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(fg, labels, stats, centroids, 8, CV_32S);
  // a segment needs depth's support: colour alone is no object
  std::vector<int> depth_pixels(size_t(n), 0);
  for (int v = 0; v < labels.rows; ++v) {
    const int* l = labels.ptr<int>(v);
    const uchar* d = depth_fg.ptr<uchar>(v);
    for (int u = 0; u < labels.cols; ++u) depth_pixels[size_t(l[u])] += d[u] != 0;
  }
  std::vector<Segment> out;
  for (int i = 1; i < n; ++i) {
    const int area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area < params.min_pixels || depth_pixels[size_t(i)] < params.min_depth_pixels) continue;
    Segment s;
    s.box = {stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP), stats.at<int>(i, cv::CC_STAT_WIDTH),
             stats.at<int>(i, cv::CC_STAT_HEIGHT)};
    s.mask = (labels(s.box) == i);
    s.pixels = area;
    out.push_back(std::move(s));
  }
  return out;
}

geometry::Footprint FitFootprint(const std::vector<cv::Point2f>& xy, double trim) {
  if (xy.size() < 3) throw std::invalid_argument("FitFootprint: needs at least 3 points");
  // the orientation of the minimum-area rectangle, the extent between the trimmed quantiles along
  // each of its axes (widened by what the trimming takes from evenly spread points): a few stray
  // returns (where depth blends an object's edge with the desk behind it) do not widen it
  const cv::RotatedRect rect = cv::minAreaRect(xy);
  const double yaw = rect.angle * M_PI / 180.0;
  const Eigen::Vector2d ax(std::cos(yaw), std::sin(yaw)), ay(-std::sin(yaw), std::cos(yaw));
  std::vector<double> u, v;
  u.reserve(xy.size());
  v.reserve(xy.size());
  for (const auto& p : xy) {
    u.push_back(ax.x() * p.x + ax.y() * p.y);
    v.push_back(ay.x() * p.x + ay.y() * p.y);
  }
  auto quantile = [](std::vector<double>& values, double q) {
    const size_t k = std::min(values.size() - 1, size_t(std::lround(q * double(values.size() - 1))));
    std::nth_element(values.begin(), values.begin() + long(k), values.end());
    return values[k];
  };
  const double u0 = quantile(u, trim), u1 = quantile(u, 1 - trim), v0 = quantile(v, trim), v1 = quantile(v, 1 - trim);
  geometry::Footprint f;
  f.yaw_rad = yaw;
  // the quantiles of points spread evenly over an extent lie `trim` of it inside its ends
  const double widen = 1 / (1 - 2 * trim);
  f.half_extents_m = {widen * std::max(0.0, u1 - u0) / 2, widen * std::max(0.0, v1 - v0) / 2};
  f.center_xy_m = ax * (u0 + u1) / 2 + ay * (v0 + v1) / 2;
  return f;
}

bool AnchorOnDesk(const RgbdFrame& frame, const geometry::Desk& desk, const cv::Rect& box, const cv::Mat& mask, Detection* d) {
  CheckFrame(frame);
  if ((box & cv::Rect(0, 0, frame.depth_m.cols, frame.depth_m.rows)) != box || mask.size() != box.size() || mask.type() != CV_8UC1) {
    throw std::invalid_argument("AnchorOnDesk: the box must lie in the frame and the mask be CV_8UC1 of its size");
  }
  const auto& k = frame.camera.intrinsics;
  std::vector<cv::Point2f> xy;
  std::vector<double> heights;
  int pixels = 0;
  int u0 = box.x + box.width, v0 = box.y + box.height, u1 = box.x, v1 = box.y;
  for (int r = 0; r < box.height; ++r) {
    const uchar* m = mask.ptr<uchar>(r);
    const float* z = frame.depth_m.ptr<float>(box.y + r);
    for (int c = 0; c < box.width; ++c) {
      if (!m[c]) continue;
      const int u = box.x + c, v = box.y + r;
      ++pixels;
      u0 = std::min(u0, u), v0 = std::min(v0, v), u1 = std::max(u1, u), v1 = std::max(v1, v);
      if (!(z[u] > 0)) continue;
      const Eigen::Vector3d p = frame.camera.T_world_cam * geometry::Deproject(k, u, v, z[u]);
      if (p.z() < desk.top_z_m + 0.001) continue;  // the desk itself (a mask's rim)
      xy.emplace_back(float(p.x()), float(p.y()));
      heights.push_back(p.z() - desk.top_z_m);
    }
  }
  if (xy.size() < 10) return false;
  d->footprint = FitFootprint(xy);
  d->position_world_m = {d->footprint.center_xy_m.x(), d->footprint.center_xy_m.y(), desk.top_z_m};
  const size_t top = std::min(heights.size() - 1, size_t(0.98 * double(heights.size())));
  std::nth_element(heights.begin(), heights.begin() + long(top), heights.end());
  d->height_m = heights[top];
  d->bbox_px = {double(u0), double(v0), double(u1), double(v1)};
  d->pixels = pixels;
  return true;
}

void MakeCrop(const RgbdFrame& frame, const cv::Mat& height_m, const Segment& segment, float* out) {
  CheckFrame(frame);
  if (height_m.size() != frame.depth_m.size() || height_m.type() != CV_32FC1 ||
      (segment.box & cv::Rect(0, 0, frame.depth_m.cols, frame.depth_m.rows)) != segment.box || segment.mask.size() != segment.box.size()) {
    throw std::invalid_argument("MakeCrop: the height image must match the frame and the segment lie in it");
  }
  // a square around the segment, grown by 15 %, clipped to the image with zero padding
  const double side = std::max(segment.box.width, segment.box.height) * 1.15 + 4;
  const cv::Point2d c(segment.box.x + segment.box.width / 2.0, segment.box.y + segment.box.height / 2.0);
  const cv::Rect square(int(std::floor(c.x - side / 2)), int(std::floor(c.y - side / 2)), int(std::ceil(side)), int(std::ceil(side)));
  const cv::Rect inside = square & cv::Rect(0, 0, frame.depth_m.cols, frame.depth_m.rows);
  cv::Mat rgb = cv::Mat::zeros(square.size(), CV_8UC3), height = cv::Mat::zeros(square.size(), CV_32FC1),
          mask = cv::Mat::zeros(square.size(), CV_8UC1);
  const cv::Rect dst = inside - square.tl();
  if (!frame.rgb.empty()) frame.rgb(inside).copyTo(rgb(dst));
  cv::Mat h = height_m(inside).clone();
  cv::patchNaNs(h, 0);
  cv::max(h, 0, h);
  h.copyTo(height(dst));
  segment.mask.copyTo(mask(segment.box - square.tl()));
  const cv::Size size(kCropSize, kCropSize);
  cv::resize(rgb, rgb, size, 0, 0, cv::INTER_AREA);
  cv::resize(height, height, size, 0, 0, cv::INTER_AREA);
  cv::resize(mask, mask, size, 0, 0, cv::INTER_AREA);
  // the square's side on the desk, in metres, at the segment's median depth
  std::vector<float> z;
  for (int r = 0; r < segment.box.height; ++r) {
    for (int col = 0; col < segment.box.width; ++col) {
      const float d = frame.depth_m.at<float>(segment.box.y + r, segment.box.x + col);
      if (segment.mask.at<uchar>(r, col) && d > 0) z.push_back(d);
    }
  }
  double depth = 1.0;
  if (!z.empty()) {
    std::nth_element(z.begin(), z.begin() + z.size() / 2, z.end());
    depth = z[z.size() / 2];
  }
  const float side_scale = float(std::clamp(side * depth / frame.camera.intrinsics.fx / kCropSideScaleM, 0.0, 1.0));
  const size_t plane = size_t(kCropSize) * kCropSize;
  for (int r = 0; r < kCropSize; ++r) {
    const cv::Vec3b* p = rgb.ptr<cv::Vec3b>(r);
    const float* hr = height.ptr<float>(r);
    const uchar* mr = mask.ptr<uchar>(r);
    for (int col = 0; col < kCropSize; ++col) {
      const size_t i = size_t(r) * kCropSize + col;
      for (int ch = 0; ch < 3; ++ch) out[ch * plane + i] = p[col][ch] / 255.f;
      out[3 * plane + i] = std::clamp(hr[col] / float(kCropHeightScaleM), 0.f, 1.f);
      out[4 * plane + i] = mr[col] / 255.f;
      out[5 * plane + i] = side_scale;
    }
  }
}

}  // namespace hitf::perception::internal

namespace hitf::perception {

std::vector<EmbeddedCandidate> EmbeddedCandidates(const RgbdFrame& frame, const geometry::Desk& desk) {
  const cv::Mat height = internal::HeightAboveDesk(frame, desk);
  std::vector<EmbeddedCandidate> out;
  for (auto& s : internal::SegmentDesk(frame, desk, height)) {
    EmbeddedCandidate c;
    if (!internal::AnchorOnDesk(frame, desk, s.box, s.mask, &c.anchored)) continue;
    c.crop.resize(size_t(kEmbeddedCropChannels) * kEmbeddedCropSize * kEmbeddedCropSize);
    internal::MakeCrop(frame, height, s, c.crop.data());
    c.box = s.box;
    c.mask = std::move(s.mask);
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace hitf::perception
