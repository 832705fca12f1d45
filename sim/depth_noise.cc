// A structured-light depth camera's errors on a rendered depth image.
#include <cmath>
#include <vector>

#include "sim/sim.h"

namespace hitf::sim {

DepthNoise::DepthNoise(DepthNoiseOptions options, uint64_t seed) : options_(options), seed_(seed) {}

void DepthNoise::Apply(const World& world, Frame& frame) {
  if (!options_.enabled || frame.depth_m.empty()) return;
  if (frame.labels.empty()) throw std::invalid_argument("DepthNoise needs the frame's segmentation labels (render with segmentation)");
  // one stream per frame, so a frame's noise depends only on the seed and how many frames came
  // before; a pixel takes one 64-bit draw (splitmix64): 24 bits for the dropout, 12 bits for a
  // standard normal from a table of its 4096 quantiles (fast enough for every frame of an episode)
  uint64_t state = SubSeed(seed_, "depth_noise.frame" + std::to_string(frames_++));
  auto next = [&state] {
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  };
  static const std::vector<float> kNormalQuantiles = [] {
    std::vector<float> q(4096);
    for (size_t i = 0; i < q.size(); ++i) {
      // the inverse normal CDF at the bin's middle, by bisection on erfc
      const double p = (double(i) + 0.5) / double(q.size());
      double lo = -8, hi = 8;
      for (int k = 0; k < 60; ++k) {
        const double mid = 0.5 * (lo + hi);
        (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
      }
      q[i] = float(0.5 * (lo + hi));
    }
    return q;
  }();
  // how each label returns the pattern: 0 plain, 1 glass, 2 metal
  const auto& labels = world.SegmentationLabels();
  std::vector<int> kind(labels.size(), 0);
  for (size_t i = 0; i < labels.size(); ++i) {
    const ObjectInfo* info = world.library().Find(labels[i]);
    if (!info) continue;
    if (info->material == "glass") kind[i] = 1;
    else if (info->material == "metal") kind[i] = 2;
  }
  const cv::Mat clean = frame.depth_m.clone();
  const float jump = float(options_.edge_jump_m);
  for (int v = 0; v < clean.rows; ++v) {
    const float* z = clean.ptr<float>(v);
    const int* label = frame.labels.ptr<int>(v);
    float* out = frame.depth_m.ptr<float>(v);
    for (int u = 0; u < clean.cols; ++u) {
      if (!(z[u] > 0)) continue;
      // an edge: a 4-neighbour at a depth jump
      bool edge = false;
      for (const auto& [du, dv] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
        const int uu = u + du, vv = v + dv;
        if (uu < 0 || vv < 0 || uu >= clean.cols || vv >= clean.rows) continue;
        if (std::abs(clean.at<float>(vv, uu) - z[u]) > jump) edge = true;
      }
      const int l = label[u];
      const int k = (l > 0 && size_t(l) < kind.size()) ? kind[size_t(l)] : 0;
      const double dropout = edge ? options_.edge_dropout : 0.0;
      const double material_dropout = k == 1 ? options_.glass_dropout : k == 2 ? options_.metal_dropout : 0.0;
      const uint64_t draw = next();
      // the chance of no return: an edge's or the material's, whichever comes first
      const double none = 1.0 - (1.0 - dropout) * (1.0 - material_dropout);
      if (double(draw >> 40) / double(1 << 24) < none) {
        out[u] = 0;
        continue;
      }
      const float gauss = kNormalQuantiles[(draw >> 12) & 4095];
      const double dz = z[u] - options_.sigma_offset_m;
      double sigma = options_.sigma_base_m + options_.sigma_quad_per_m * dz * dz;
      if (k == 1) sigma *= options_.glass_noise_scale;
      if (k == 2) sigma *= options_.metal_noise_scale;
      out[u] = std::max(0.f, z[u] + float(sigma) * gauss);
    }
  }
}

}  // namespace hitf::sim
