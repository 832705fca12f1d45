// Painted faces: the per-user face texture with its expression, the procedural identities, and
// the per-frame conditions a face camera sees them under.
#include <algorithm>
#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

#include "sim/sim.h"

namespace hitf::sim {
namespace {

cv::Scalar ToScalar(const Rgb& c, double gain = 1.0) {
  auto ch = [&](float v) { return std::clamp(v * gain, 0.0, 1.0) * 255.0; };
  return cv::Scalar(ch(c[0]), ch(c[1]), ch(c[2]));  // the image is RGB
}

// the palettes procedural identities draw from (RGB, 0..1)
constexpr Rgb kSkins[] = {{0.96f, 0.84f, 0.74f}, {0.90f, 0.75f, 0.62f}, {0.84f, 0.66f, 0.52f},
                          {0.72f, 0.53f, 0.40f}, {0.58f, 0.41f, 0.30f}, {0.42f, 0.29f, 0.21f}};
constexpr Rgb kHairColors[] = {{0.08f, 0.06f, 0.05f}, {0.22f, 0.12f, 0.06f}, {0.45f, 0.28f, 0.12f},
                               {0.78f, 0.62f, 0.35f}, {0.55f, 0.20f, 0.08f}, {0.65f, 0.65f, 0.65f}};
constexpr const char* kHairStyles[] = {"short", "long", "bald"};

// the traits that tell one painted identity from another, drawn from its seed (positions and
// sizes on the 256 px canvas)
struct FaceFeatures {
  double eye_dx, eye_y, eye_rx, eye_ry, brow_lift, brow_tilt, nose_len, mouth_w, mouth_y, lip_gain;
  Rgb iris;
  double brow_w, nose_w;
  bool mole;
  double mole_x, mole_y;
  bool beard;
};

FaceFeatures DrawFeatures(uint64_t seed) {
  std::mt19937_64 rng(SubSeed(seed, "face.features"));
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  const double eye_dx = 44 + 6 * jitter(rng), eye_y = 112 + 6 * jitter(rng);
  const double eye_rx = 15 + 3 * jitter(rng), eye_ry = 8 + 2 * jitter(rng);
  const double brow_lift = 20 + 4 * jitter(rng), brow_tilt = 4 * jitter(rng);
  const double nose_len = 34 + 6 * jitter(rng), mouth_w = 34 + 8 * jitter(rng), mouth_y = 196 + 6 * jitter(rng);
  const double lip_gain = 0.75 + 0.1 * jitter(rng);
  const Rgb iris{float(0.25 + 0.2 * jitter(rng)), float(0.2 + 0.15 * std::abs(jitter(rng))), float(0.1 + 0.1 * std::abs(jitter(rng)))};
  // further traits: brow weight, nose width, a mole, a beard shadow
  const double brow_w = 6 + 3 * jitter(rng), nose_w = 14 + 5 * jitter(rng);
  const bool mole = jitter(rng) > 0.2;
  const double mole_x = 128 + 70 * jitter(rng), mole_y = 150 + 40 * jitter(rng);
  const bool beard = jitter(rng) > 0.6;
  return {eye_dx, eye_y, eye_rx, eye_ry, brow_lift, brow_tilt, nose_len, mouth_w, mouth_y, lip_gain,
          iris, brow_w, nose_w, mole, mole_x, mole_y, beard};
}

// draws on a size_px image in the coordinates of the 256 px canvas
struct Painter {
  cv::Mat& img;
  double s;
  int thick;
  cv::Point P(double x, double y) const { return cv::Point(int(x * s), int(y * s)); }
  cv::Size S(double w, double h) const { return cv::Size(std::max(1, int(w * s)), std::max(1, int(h * s))); }

  // shading, beard, hair and mole
  void Head(const FaceFeatures& f, const FaceAppearance& face) const {
    const bool beard = f.beard, mole = f.mole;
    const double mole_x = f.mole_x, mole_y = f.mole_y;
    // shading toward the edges of the face
    cv::ellipse(img, P(128, 140), S(150, 170), 0, 0, 360, ToScalar(face.skin, 0.88), int(40 * s));
    if (beard) cv::ellipse(img, P(128, 215), S(80, 45), 0, 0, 360, ToScalar(face.skin, 0.72), cv::FILLED);
    // hair
    if (face.hair != "bald") {
      cv::ellipse(img, P(128, 10), S(150, 62), 0, 0, 360, ToScalar(face.hair_color), cv::FILLED);
      if (face.hair == "long") {
        cv::rectangle(img, P(0, 0), P(30, 256), ToScalar(face.hair_color), cv::FILLED);
        cv::rectangle(img, P(226, 0), P(256, 256), ToScalar(face.hair_color), cv::FILLED);
      }
    }
    if (mole) cv::circle(img, P(mole_x, mole_y), std::max(1, int(4 * s)), ToScalar(face.skin, 0.45), cv::FILLED);
  }

  // eyebrows, eyes, cheeks and glasses
  void Eyes(const FaceFeatures& f, const FaceAppearance& face, const FaceConditions& cond, bool glasses) const {
    const double eye_dx = f.eye_dx, eye_y = f.eye_y, eye_rx = f.eye_rx, eye_ry = f.eye_ry;
    const double brow_lift = f.brow_lift, brow_tilt = f.brow_tilt, brow_w = f.brow_w;
    const Rgb& iris = f.iris;
    for (int side : {-1, 1}) {
      const double cx = 128 + side * eye_dx;
      // eyebrow
      cv::line(img, P(cx - 18, eye_y - brow_lift + side * brow_tilt), P(cx + 18, eye_y - brow_lift - side * brow_tilt),
               ToScalar(face.hair_color, 0.8), std::max(1, int(brow_w * s)));
      if (cond.eyes_closed) {
        cv::ellipse(img, P(cx, eye_y), S(eye_rx, eye_ry), 0, 0, 180, ToScalar(face.skin, 0.55), std::max(1, int(2 * s)));
      } else {
        // eye white, iris, pupil
        cv::ellipse(img, P(cx, eye_y), S(eye_rx, eye_ry), 0, 0, 360, cv::Scalar(245, 245, 240), cv::FILLED);
        cv::circle(img, P(cx, eye_y), int(7 * s), ToScalar(iris), cv::FILLED);
        cv::circle(img, P(cx, eye_y), int(3 * s), cv::Scalar(10, 10, 10), cv::FILLED);
        cv::ellipse(img, P(cx, eye_y), S(eye_rx, eye_ry), 0, 0, 360, ToScalar(face.skin, 0.55), std::max(1, int(2 * s)));
      }
      // cheek (flushed more in a smile)
      cv::circle(img, P(cx + side * 8, eye_y + 52 - 4 * cond.smile), int(14 * s),
                 ToScalar({face.skin[0], face.skin[1] * float(0.9 - 0.05 * cond.smile), face.skin[2] * float(0.9 - 0.05 * cond.smile)}),
                 cv::FILLED);
      if (glasses) {
        cv::circle(img, P(cx, eye_y), int(27 * s), cv::Scalar(25, 25, 30), thick);
        cv::line(img, P(cx + side * 27, eye_y - 4), P(side > 0 ? 256 : 0, eye_y - 10), cv::Scalar(25, 25, 30), thick);
      }
    }
    if (glasses) cv::line(img, P(128 - eye_dx + 27, eye_y - 4), P(128 + eye_dx - 27, eye_y - 4), cv::Scalar(25, 25, 30), thick);
  }

  void NoseAndMouth(const FaceFeatures& f, const FaceAppearance& face, const FaceConditions& cond) const {
    const double eye_y = f.eye_y, nose_w = f.nose_w, nose_len = f.nose_len;
    const double mouth_w = f.mouth_w, mouth_y = f.mouth_y, lip_gain = f.lip_gain;
    // nose
    cv::line(img, P(128, eye_y + 6), P(128 - nose_w / 2, eye_y + 6 + nose_len), ToScalar(face.skin, 0.7), thick);
    cv::line(img, P(128 - nose_w / 2, eye_y + 6 + nose_len), P(128 + nose_w / 2, eye_y + 4 + nose_len), ToScalar(face.skin, 0.7), thick);
    // mouth: lips as a curve whose corners rise with the smile; a dark opening when open
    const double lift = 12 * cond.smile, open_h = 3 + 14 * cond.mouth_open;
    std::vector<cv::Point> upper, lower;
    for (int k = 0; k <= 16; ++k) {
      const double t = -1.0 + k / 8.0, x = 128 + mouth_w * t;
      const double y = mouth_y - lift * t * t;
      upper.push_back(P(x, y - 8 * (1 - t * t) - 1));
      lower.push_back(P(x, y + (9 + open_h) * (1 - t * t) + 1));
    }
    std::vector<cv::Point> lips(upper.begin(), upper.end());
    lips.insert(lips.end(), lower.rbegin(), lower.rend());
    cv::fillPoly(img, std::vector<std::vector<cv::Point>>{lips}, ToScalar({0.75f, 0.3f, 0.3f}, lip_gain));
    if (cond.mouth_open > 0) {
      cv::ellipse(img, P(128, mouth_y + open_h / 2 - lift * 0.3), S(mouth_w * 0.7, open_h), 0, 0, 360, cv::Scalar(60, 20, 20), cv::FILLED);
    } else {
      std::vector<cv::Point> seam;
      for (int k = 0; k <= 16; ++k) {
        const double t = -1.0 + k / 8.0;
        seam.push_back(P(128 + mouth_w * t, mouth_y - lift * t * t));
      }
      cv::polylines(img, seam, false, cv::Scalar(90, 30, 30), std::max(1, int(2 * s)));
    }
  }
};

}  // namespace

FaceConditions SampleFaceConditions(std::mt19937_64& rng, const FaceVariation& v) {
  std::uniform_real_distribution<double> u(0.0, 1.0), sym(-1.0, 1.0);
  FaceConditions c;
  c.yaw_deg = v.max_yaw_deg * sym(rng);
  c.pitch_deg = v.max_pitch_deg * sym(rng);
  if (u(rng) < v.p_smile) c.smile = 0.3 + 0.7 * u(rng);
  if (u(rng) < v.p_mouth_open) c.mouth_open = 0.3 + 0.7 * u(rng);
  c.eyes_closed = u(rng) < v.p_blink;
  c.glasses_off = u(rng) < v.p_glasses_off;
  if (u(rng) < v.p_occluded) {
    c.occluder = u(rng) < 0.5 ? FaceOccluder::kHand : FaceOccluder::kCup;
    c.occlusion = 0.15 + (v.max_occlusion - 0.15) * u(rng);
    c.occluder_dx_m = 0.04 * sym(rng);
  }
  return c;
}

FaceAppearance SyntheticFace(uint64_t seed) {
  std::mt19937_64 rng(SubSeed(seed, "face.identity"));
  auto pick = [&](size_t n) { return std::uniform_int_distribution<size_t>(0, n - 1)(rng); };
  std::uniform_real_distribution<float> shade(-0.04f, 0.04f);
  FaceAppearance f;
  f.seed = seed;
  f.skin = kSkins[pick(std::size(kSkins))];
  for (auto& ch : f.skin) ch = std::clamp(ch + shade(rng), 0.0f, 1.0f);
  f.hair = kHairStyles[std::min<size_t>(pick(7) / 3, 2)];  // short and long as often, bald less
  f.hair_color = kHairColors[pick(std::size(kHairColors))];
  f.glasses = std::uniform_real_distribution<double>(0, 1)(rng) < 0.3;
  return f;
}

FaceAppearance LookAlikeFace(const FaceAppearance& like, uint64_t seed) {
  FaceAppearance f = like;
  f.seed = seed;
  return f;
}

cv::Mat PaintFace(const FaceAppearance& face, int size_px, const FaceConditions& cond) {
  const double s = size_px / 256.0;  // features are laid out on a 256 px canvas
  const FaceFeatures f = DrawFeatures(face.seed);

  const bool glasses = face.glasses && !cond.glasses_off;
  cv::Mat img(size_px, size_px, CV_8UC3, ToScalar(face.skin));
  const Painter painter{img, s, std::max(1, int(4 * s))};
  painter.Head(f, face);
  painter.Eyes(f, face, cond, glasses);
  painter.NoseAndMouth(f, face, cond);
  return img;
}

}  // namespace hitf::sim
