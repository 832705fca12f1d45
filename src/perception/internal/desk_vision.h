// Shared by the perception backends (private to hitf_perception, and used by `hitf dataset` to make
// training crops through the same code the embedded backend runs): the height of every pixel above
// the desk plane, depth-plane segmentation of what stands on the desk, 3-D anchoring of a mask, and
// the crop tensor the embedded CNN reads.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "geometry/geometry.h"
#include "perception/perception.h"

namespace hitf::perception::internal {

/// Height above the desk top of every pixel (CV_32FC1, metres; NaN where the depth has no return
/// over the desk's part of the image, -infinity where the point lies off the desk top, e.g. the
/// seated user or the arm's base, and everywhere outside the desk's part of the image). Depth is median-filtered (5x5) first, which takes most of a
/// structured-light camera's per-pixel noise out.
cv::Mat HeightAboveDesk(const RgbdFrame& frame, const geometry::Desk& desk);

/// Parameters of the depth-plane segmentation.
struct SegmentationParams {
  double min_height_m = 0.0025;  // a pixel this far above the desk plane is foreground
  int min_pixels = 40;           // smaller segments are dropped
  int open_px = 3;               // specks narrower than this are opened away
  double flat_cap_m = 0.006;     // flat objects: pixels below this height are averaged ...
  int flat_box_px = 9;           // ... over a box this wide ...
  double flat_height_m = 0.0013; // ... and a mean above this is foreground
  int join_px = 3;               // gaps narrower than this inside a segment are closed
  int colour_box_px = 41;        // the desk's colour is averaged over a box this wide ...
  double colour_contrast = 0.25; // ... and a pixel this far from it (sum of |RGB| over the desk's) joins a segment it touches
  int min_depth_pixels = 10;     // a segment needs this many pixels found by depth
};

/// One connected segment of things standing on the desk.
struct Segment {
  cv::Rect box;   // in the frame
  cv::Mat mask;   // CV_8UC1, the size of `box`, 255 inside the segment
  int pixels = 0;
};

/// Segments what stands on the desk top (its outline projected into the image): pixels above the
/// desk plane, flat objects found by averaging low pixels, and no-return blobs too large to be edge
/// dropouts (glass, shiny metal), as connected components; pixels whose colour is unlike the desk
/// around them join the segments they touch (colour alone makes none).
std::vector<Segment> SegmentDesk(const RgbdFrame& frame, const geometry::Desk& desk, const cv::Mat& height_m,
                                 const SegmentationParams& params = {});

/// The footprint of points on the desk top: the minimum-area rectangle's orientation, and along
/// each of its axes the extent between the `trim` and 1 - `trim` quantiles of the points, widened
/// by 1 / (1 - 2 trim) (exact for points spread evenly over a rectangle).
/// std::invalid_argument for fewer than 3 points.
geometry::Footprint FitFootprint(const std::vector<cv::Point2f>& xy, double trim = 0.01);

/// Fills `d`'s position, footprint, box and pixel count from the mask's pixels with a depth return
/// more than 1 mm above the desk, deprojected to the world and projected on the desk top
/// (FitFootprint). Returns false when fewer than 10 such pixels exist.
/// std::invalid_argument when the box leaves the frame or the mask is not CV_8UC1 of its size.
bool AnchorOnDesk(const RgbdFrame& frame, const geometry::Desk& desk, const cv::Rect& box, const cv::Mat& mask, Detection* d);

/// The embedded CNN's input: kCropChannels x kCropSize x kCropSize float32 (NCHW, one crop):
///   0-2  R, G, B in [0, 1] of the segment's square box (grown by 15 %), resized
///   3    height above the desk / kCropHeightScaleM, clipped to [0, 1] (0 where unknown)
///   4    the segment's mask (1 inside)
///   5    constant: the square's side in metres on the desk / kCropSideScaleM, clipped to [0, 1]
inline constexpr int kCropSize = kEmbeddedCropSize;
inline constexpr int kCropChannels = kEmbeddedCropChannels;
inline constexpr double kCropHeightScaleM = 0.30;
inline constexpr double kCropSideScaleM = 0.40;
/// Writes one crop (kCropChannels * kCropSize * kCropSize floats) to `out`.
void MakeCrop(const RgbdFrame& frame, const cv::Mat& height_m, const Segment& segment, float* out);

}  // namespace hitf::perception::internal
