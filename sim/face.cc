#include <random>

#include <opencv2/imgproc.hpp>

#include "sim/sim.h"

namespace hitf::sim {
namespace {

cv::Scalar ToScalar(const Rgb& c, double gain = 1.0) {
  auto ch = [&](float v) { return std::clamp(v * gain, 0.0, 1.0) * 255.0; };
  return cv::Scalar(ch(c[0]), ch(c[1]), ch(c[2]));  // the image is RGB
}

}  // namespace

cv::Mat PaintFace(const FaceAppearance& face, int size_px) {
  const double s = size_px / 256.0;  // features are laid out on a 256 px canvas
  std::mt19937_64 rng(SubSeed(face.seed, "face.features"));
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  const double eye_dx = 44 + 6 * jitter(rng), eye_y = 112 + 6 * jitter(rng);
  const double eye_rx = 15 + 3 * jitter(rng), eye_ry = 8 + 2 * jitter(rng);
  const double brow_lift = 20 + 4 * jitter(rng), brow_tilt = 4 * jitter(rng);
  const double nose_len = 34 + 6 * jitter(rng), mouth_w = 34 + 8 * jitter(rng), mouth_y = 196 + 6 * jitter(rng);
  const double lip_gain = 0.75 + 0.1 * jitter(rng);
  const Rgb iris{float(0.25 + 0.2 * jitter(rng)), float(0.2 + 0.15 * std::abs(jitter(rng))), float(0.1 + 0.1 * std::abs(jitter(rng)))};

  cv::Mat img(size_px, size_px, CV_8UC3, ToScalar(face.skin));
  auto P = [&](double x, double y) { return cv::Point(int(x * s), int(y * s)); };
  auto S = [&](double w, double h) { return cv::Size(std::max(1, int(w * s)), std::max(1, int(h * s))); };
  const int thick = std::max(1, int(4 * s));

  // shading toward the edges of the face
  cv::ellipse(img, P(128, 140), S(150, 170), 0, 0, 360, ToScalar(face.skin, 0.88), int(40 * s));
  // hair
  if (face.hair != "bald") {
    cv::ellipse(img, P(128, 10), S(150, 62), 0, 0, 360, ToScalar(face.hair_color), cv::FILLED);
    if (face.hair == "long") {
      cv::rectangle(img, P(0, 0), P(30, 256), ToScalar(face.hair_color), cv::FILLED);
      cv::rectangle(img, P(226, 0), P(256, 256), ToScalar(face.hair_color), cv::FILLED);
    }
  }
  for (int side : {-1, 1}) {
    const double cx = 128 + side * eye_dx;
    // eyebrow
    cv::line(img, P(cx - 18, eye_y - brow_lift + side * brow_tilt), P(cx + 18, eye_y - brow_lift - side * brow_tilt),
             ToScalar(face.hair_color, 0.8), int(6 * s));
    // eye white, iris, pupil
    cv::ellipse(img, P(cx, eye_y), S(eye_rx, eye_ry), 0, 0, 360, cv::Scalar(245, 245, 240), cv::FILLED);
    cv::circle(img, P(cx, eye_y), int(7 * s), ToScalar(iris), cv::FILLED);
    cv::circle(img, P(cx, eye_y), int(3 * s), cv::Scalar(10, 10, 10), cv::FILLED);
    cv::ellipse(img, P(cx, eye_y), S(eye_rx, eye_ry), 0, 0, 360, ToScalar(face.skin, 0.55), std::max(1, int(2 * s)));
    // cheek
    cv::circle(img, P(cx + side * 8, eye_y + 52), int(14 * s), ToScalar({face.skin[0], face.skin[1] * 0.9f, face.skin[2] * 0.9f}),
               cv::FILLED);
    if (face.glasses) {
      cv::circle(img, P(cx, eye_y), int(27 * s), cv::Scalar(25, 25, 30), thick);
      cv::line(img, P(cx + side * 27, eye_y - 4), P(side > 0 ? 256 : 0, eye_y - 10), cv::Scalar(25, 25, 30), thick);
    }
  }
  if (face.glasses) cv::line(img, P(128 - eye_dx + 27, eye_y - 4), P(128 + eye_dx - 27, eye_y - 4), cv::Scalar(25, 25, 30), thick);
  // nose
  cv::line(img, P(128, eye_y + 6), P(122, eye_y + 6 + nose_len), ToScalar(face.skin, 0.7), thick);
  cv::line(img, P(122, eye_y + 6 + nose_len), P(136, eye_y + 4 + nose_len), ToScalar(face.skin, 0.7), thick);
  // mouth
  cv::ellipse(img, P(128, mouth_y), S(mouth_w, 9), 0, 0, 360, ToScalar({0.75f, 0.3f, 0.3f}, lip_gain), cv::FILLED);
  cv::line(img, P(128 - mouth_w, mouth_y), P(128 + mouth_w, mouth_y), cv::Scalar(90, 30, 30), std::max(1, int(2 * s)));
  return img;
}

}  // namespace hitf::sim
