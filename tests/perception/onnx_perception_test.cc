// The onnx perception backend: YOLOv5's letterbox and output decoding, CLIP's preprocessing and
// zero-shot Top-1, the text-embeddings file, and the backend end to end on the tiny fixtures in
// tests/data/onnx (made by tests/perception/onnx_fixtures/make_onnx_fixtures.py, whose docstring
// lists the detector's six rows and what each one tests).
#include <unistd.h>

#include <cmath>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include "common/common.h"
#include "perception/internal/onnx_decode.h"
#include "perception/perception.h"

#include "tests/test_files.h"

namespace hitf::perception {
namespace {

namespace fs = std::filesystem;
using internal::Letterbox;
using internal::YoloBox;

const fs::path kFixtures = testing_files::SourceRoot() / "tests" / "data" / "onnx";

std::filesystem::path TempDir() { return testing_files::TestTempDir("onnx"); }

using testing_files::WriteTestFile;

// A 1 x N x 8 YOLOv5 output (3 classes) from its rows.
cv::Mat YoloOutput(const std::vector<std::array<float, 8>>& rows) {
  const int dims[3] = {1, int(rows.size()), 8};
  cv::Mat out(3, dims, CV_32F);
  for (size_t i = 0; i < rows.size(); ++i) std::copy(rows[i].begin(), rows[i].end(), out.ptr<float>() + i * 8);
  return out;
}

// The fixture detector's rows (see make_onnx_fixtures.py): cx, cy, w, h, objectness, cup, book, pen.
const std::vector<std::array<float, 8>> kFixtureRows = {
    {20, 32, 16, 16, 0.90f, 0.9f, 0.1f, 0.05f}, {21, 33, 16, 16, 0.80f, 0.7f, 0.2f, 0.10f},
    {50, 30, 8, 8, 0.20f, 0.1f, 0.1f, 0.90f},   {46, 14, 12, 16, 0.95f, 0.2f, 0.8f, 0.30f},
    {20, 32, 16, 16, 0.70f, 0.1f, 0.1f, 0.60f}, {56, 48, 8, 8, 0.90f, 0.6f, 0.1f, 0.10f},
};

void ExpectRect(const cv::Rect2d& r, double x, double y, double w, double h) {
  EXPECT_NEAR(r.x, x, 1e-3);
  EXPECT_NEAR(r.y, y, 1e-3);
  EXPECT_NEAR(r.width, w, 1e-3);
  EXPECT_NEAR(r.height, h, 1e-3);
}

// ---------------------------------------------------------------------------------------------
// Letterbox and decoding

TEST(OnnxLetterbox, ScalesTheLongSideAndPadsCentred) {
  const cv::Mat landscape(480, 640, CV_8UC3, cv::Scalar(10, 20, 30));
  Letterbox lb;
  const cv::Mat out = internal::LetterboxImage(landscape, 64, &lb);
  ASSERT_EQ(out.size(), cv::Size(64, 64));
  ASSERT_EQ(out.type(), CV_8UC3);
  EXPECT_DOUBLE_EQ(lb.scale, 0.1);
  EXPECT_EQ(lb.pad_x, 0);
  EXPECT_EQ(lb.pad_y, 8);
  EXPECT_EQ(lb.size, 64);
  const cv::Vec3b grey(114, 114, 114), image(10, 20, 30);
  EXPECT_EQ(out.at<cv::Vec3b>(7, 32), grey);
  EXPECT_EQ(out.at<cv::Vec3b>(8, 0), image);
  EXPECT_EQ(out.at<cv::Vec3b>(55, 63), image);
  EXPECT_EQ(out.at<cv::Vec3b>(56, 32), grey);

  const cv::Mat portrait(200, 100, CV_8UC3, cv::Scalar(1, 2, 3));
  internal::LetterboxImage(portrait, 64, &lb);
  EXPECT_DOUBLE_EQ(lb.scale, 0.32);
  EXPECT_EQ(lb.pad_x, 16);
  EXPECT_EQ(lb.pad_y, 0);
  // an odd padding (47 rows in 64: 17 to share) puts the extra row below, as YOLOv5 does
  internal::LetterboxImage(cv::Mat(470, 640, CV_8UC3, cv::Scalar(0)), 64, &lb);
  EXPECT_EQ(lb.pad_y, 8);
  EXPECT_THROW(internal::LetterboxImage(cv::Mat(4, 4, CV_8UC1), 64, &lb), std::invalid_argument);
}

TEST(OnnxDecode, MapsBoxesBackToTheImageAndClipsThem) {
  Letterbox lb;
  internal::LetterboxImage(cv::Mat(480, 640, CV_8UC3, cv::Scalar(0)), 64, &lb);
  const auto boxes = internal::DecodeYolov5(YoloOutput({{20, 32, 16, 16, 1, 0.9f, 0, 0},
                                                        {46, 14, 12, 16, 1, 0, 0.8f, 0},   // reaches above the image
                                                        {32, 4, 8, 4, 1, 0, 0, 0.7f}}),  // wholly in the top padding
                                            lb, 3, 0.25, 0.45, cv::Size(640, 480));
  ASSERT_EQ(boxes.size(), 2u);
  ExpectRect(boxes[0].box_px, 120, 160, 160, 160);
  EXPECT_EQ(boxes[0].class_id, 0);
  ExpectRect(boxes[1].box_px, 400, 0, 120, 140);
  EXPECT_EQ(boxes[1].class_id, 1);
  // a portrait image: the padding is on the left and right
  internal::LetterboxImage(cv::Mat(200, 100, CV_8UC3, cv::Scalar(0)), 64, &lb);
  const auto portrait = internal::DecodeYolov5(YoloOutput({{32, 32, 32, 64, 1, 1, 0, 0}}), lb, 3, 0.25, 0.45, cv::Size(100, 200));
  ASSERT_EQ(portrait.size(), 1u);
  ExpectRect(portrait[0].box_px, 0, 0, 100, 200);
}

TEST(OnnxDecode, ThresholdClassChoiceAndClassWiseNms) {
  Letterbox lb;
  internal::LetterboxImage(cv::Mat(480, 640, CV_8UC3, cv::Scalar(0)), 64, &lb);
  const auto boxes = internal::DecodeYolov5(YoloOutput(kFixtureRows), lb, 3, 0.25, 0.45, cv::Size(640, 480));
  // row 1 (an overlapping cup) loses to row 0 in NMS, row 2 (a pen at 0.18) is under the
  // threshold, row 4 (a pen in row 0's box) survives: NMS is class-wise; best score first
  ASSERT_EQ(boxes.size(), 4u);
  const std::vector<std::pair<int, double>> expected = {{0, 0.81}, {1, 0.76}, {0, 0.54}, {2, 0.42}};
  for (size_t i = 0; i < boxes.size(); ++i) {
    EXPECT_EQ(boxes[i].class_id, expected[i].first) << i;
    EXPECT_NEAR(boxes[i].score, expected[i].second, 1e-5) << i;
  }
  ExpectRect(boxes[0].box_px, 120, 160, 160, 160);
  ExpectRect(boxes[2].box_px, 520, 360, 80, 80);
  ExpectRect(boxes[3].box_px, 120, 160, 160, 160);
  // a looser NMS keeps the overlapping cup; a higher threshold drops the weaker boxes
  EXPECT_EQ(internal::DecodeYolov5(YoloOutput(kFixtureRows), lb, 3, 0.25, 0.9, cv::Size(640, 480)).size(), 5u);
  EXPECT_EQ(internal::DecodeYolov5(YoloOutput(kFixtureRows), lb, 3, 0.6, 0.45, cv::Size(640, 480)).size(), 2u);
  EXPECT_TRUE(internal::DecodeYolov5(YoloOutput({}), lb, 3, 0.25, 0.45, cv::Size(640, 480)).empty());
}

TEST(OnnxDecode, RejectsAnOutputOfAnotherShape) {
  Letterbox lb;
  internal::LetterboxImage(cv::Mat(480, 640, CV_8UC3, cv::Scalar(0)), 64, &lb);
  const auto message = [&](const cv::Mat& out) {
    try {
      internal::DecodeYolov5(out, lb, 3, 0.25, 0.45, cv::Size(640, 480));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("decoded");
  };
  const int nine[3] = {1, 6, 9}, batch[3] = {2, 6, 8};
  EXPECT_NE(message(cv::Mat(3, nine, CV_32F, cv::Scalar(0))).find("1x6x9"), std::string::npos);
  EXPECT_NE(message(cv::Mat(3, nine, CV_32F, cv::Scalar(0))).find("1xNx8"), std::string::npos);
  EXPECT_NE(message(cv::Mat(3, batch, CV_32F, cv::Scalar(0))).find("2x6x8"), std::string::npos);
  EXPECT_NE(message(cv::Mat(6, 8, CV_32F, cv::Scalar(0))).find("6x8"), std::string::npos);
  EXPECT_NE(message(cv::Mat(3, batch, CV_64F, cv::Scalar(0)).reshape(1, {1, 12, 8})).find("float32"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// CLIP

TEST(OnnxClip, BlobResizesTheShortSideCentreCropsAndNormalizes) {
  // 30 x 10: green, red, blue thirds; at resolution 10 only the red middle survives the crop
  cv::Mat crop(10, 30, CV_8UC3, cv::Scalar(0, 255, 0));
  crop(cv::Rect(10, 0, 10, 10)).setTo(cv::Scalar(255, 0, 0));
  crop(cv::Rect(20, 0, 10, 10)).setTo(cv::Scalar(0, 0, 255));
  const cv::Mat blob = internal::ClipBlob(crop, 10);
  ASSERT_EQ(blob.dims, 4);
  EXPECT_EQ(blob.size[0], 1);
  EXPECT_EQ(blob.size[1], 3);
  EXPECT_EQ(blob.size[2], 10);
  EXPECT_EQ(blob.size[3], 10);
  EXPECT_EQ(blob.type(), CV_32F);
  const float* p = blob.ptr<float>();
  const float red[3] = {(1 - 0.48145466f) / 0.26862954f, (0 - 0.4578275f) / 0.26130258f, (0 - 0.40821073f) / 0.27577711f};
  for (int c = 0; c < 3; ++c) {
    for (int i = 2; i < 8; ++i) EXPECT_NEAR(p[c * 100 + 5 * 10 + i], red[c], 1e-3) << "channel " << c << " column " << i;
  }
  // resizing: any crop gives R x R
  const cv::Mat tall = internal::ClipBlob(cv::Mat(300, 40, CV_8UC3, cv::Scalar(9, 9, 9)), 24);
  EXPECT_EQ(tall.size[2], 24);
  EXPECT_EQ(tall.size[3], 24);
  EXPECT_THROW(internal::ClipBlob(cv::Mat(), 24), std::invalid_argument);
}

TEST(OnnxClip, ZeroShotTop1NormalizesAndSoftmaxes) {
  const auto top = internal::ZeroShotTop1({2, 0, 0}, {{"a", {5, 0, 0}}, {"b", {0, 1, 0}}, {"c", {-1, 0, 0}}});
  EXPECT_EQ(top.word, "a");
  EXPECT_NEAR(top.probability, 1.0, 1e-9);
  // two close words: the softmax of 100 x cosine
  const double c1 = 1 / std::sqrt(1.01), c2 = 1 / std::sqrt(1.0144);
  const auto close = internal::ZeroShotTop1({1, 0}, {{"far", {1, 0.12f}}, {"near", {1, 0.1f}}});
  EXPECT_EQ(close.word, "near");
  EXPECT_NEAR(close.probability, 1 / (1 + std::exp(100 * (c2 - c1))), 1e-4);
  // a tie: the first, and the probabilities share 1
  const auto tie = internal::ZeroShotTop1({1, 1}, {{"x", {1, 0}}, {"y", {0, 1}}});
  EXPECT_EQ(tie.word, "x");
  EXPECT_NEAR(tie.probability, 0.5, 1e-9);
  EXPECT_THROW(internal::ZeroShotTop1({1, 0}, {{"x", {1, 0, 0}}}), std::invalid_argument);
  EXPECT_THROW(internal::ZeroShotTop1({1, 0}, {}), std::invalid_argument);
  EXPECT_THROW(internal::ZeroShotTop1({}, {{"x", {}}}), std::invalid_argument);
}

TEST(OnnxClip, ReadsTheTextEmbeddingsFixture) {
  const auto text = internal::ReadClipTextEmbeddings(kFixtures / "tiny_clip_text.json");
  EXPECT_EQ(text.dim, 4);
  ASSERT_EQ(text.heads.size(), 3u);
  ASSERT_EQ(text.heads.at("color").size(), 4u);
  EXPECT_EQ(text.heads.at("color")[0].first, "blue");  // in key order
  EXPECT_EQ(text.heads.at("shape").size(), 2u);
  EXPECT_EQ(text.heads.at("material").size(), 2u);
}

TEST(OnnxClip, TextEmbeddingErrorsNameTheField) {
  const auto dir = TempDir();
  const auto error = [&](const std::string& json) {
    const auto path = WriteTestFile(dir / "text.json", json);
    try {
      internal::ReadClipTextEmbeddings(path);
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), path.string());
      return e.field() + ": " + e.reason();
    }
    return std::string("read");
  };
  const std::string color = R"("color": {"blue": [0, 0, 1, 0], "red": [1, 0, 0, 0]})";
  const std::string shape = R"("shape": {"box": [1, 1, 0, 0]})";
  const std::string material = R"("material": {"paper": [0, 1, 1, 0]})";
  EXPECT_EQ(error("{" + color + ", " + shape + ", " + material + "}"), "read");
  EXPECT_NE(error("{" + color + ", " + shape + "}").find("material: missing"), std::string::npos);
  EXPECT_EQ(error(R"({"color": {"blue": [0, 0, 1, 0], "red": [1, 0, 0]}, )" + shape + ", " + material + "}"),
            "color.red: expected 4 numbers (as the first vector), got 3");
  EXPECT_EQ(error("{" + color + ", " + shape + R"(, "material": {"paper": [0, 1, 1]}})").rfind("material.paper: expected 4", 0), 0u);
  EXPECT_EQ(error("{" + color + ", " + shape + ", " + material + R"(, "category": {}})").rfind("category: unknown key", 0), 0u);
  EXPECT_EQ(error("{" + color + R"(, "shape": {}, )" + material + "}"), "shape: holds no words");
  EXPECT_EQ(error("{" + color + R"(, "shape": [1, 2], )" + material + "}").rfind("shape: expected an object", 0), 0u);
  EXPECT_EQ(error("{" + color + R"(, "shape": {"box": [1, "x", 0, 0]}, )" + material + "}").rfind("shape.box: expected numbers", 0), 0u);
  EXPECT_EQ(error("{" + color + R"(, "shape": {"box": [1e39, 0, 0, 0]}, )" + material + "}").rfind("shape.box: holds a number", 0), 0u);
  EXPECT_EQ(error("{" + color + R"(, "shape": {"box": [0, 0, 0, 0]}, )" + material + "}").rfind("shape.box: is all zeros", 0), 0u);
  EXPECT_EQ(error(R"({"color": {"red": []}, )" + shape + ", " + material + "}"), "color.red: holds no numbers");
  EXPECT_NE(error("[1, 2]"), "read");
  EXPECT_NE(error("{"), "read");
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// The fixtures through OpenCV, then through the backend

TEST(OnnxFixtures, DeclareTheirInputShapes) {
  EXPECT_EQ(internal::OnnxGraphInputShape(kFixtures / "tiny_yolov5.onnx"), (std::vector<int64_t>{1, 3, 64, 64}));
  EXPECT_EQ(internal::OnnxGraphInputShape(kFixtures / "tiny_clip_image.onnx"), (std::vector<int64_t>{1, 3, 32, 32}));
  EXPECT_EQ(internal::OnnxGraphInputShape(kFixtures / "tiny_classes.txt"), std::nullopt);
  EXPECT_EQ(internal::OnnxGraphInputShape(kFixtures / "no_such.onnx"), std::nullopt);
}

TEST(OnnxFixtures, RunInOpenCvAsDocumented) {
  cv::dnn::Net yolo = cv::dnn::readNetFromONNX((kFixtures / "tiny_yolov5.onnx").string());
  const int in[4] = {1, 3, 64, 64};
  cv::Mat noise(4, in, CV_32F);
  cv::randu(noise, 0, 1);
  yolo.setInput(noise);
  const cv::Mat out = yolo.forward();
  ASSERT_EQ(out.dims, 3);
  ASSERT_EQ(out.size[1], 6);
  ASSERT_EQ(out.size[2], 8);
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 8; ++j) EXPECT_NEAR(out.ptr<float>()[i * 8 + j], kFixtureRows[size_t(i)][size_t(j)], 1e-6);
  }
  cv::dnn::Net clip = cv::dnn::readNetFromONNX((kFixtures / "tiny_clip_image.onnx").string());
  const auto text = internal::ReadClipTextEmbeddings(kFixtures / "tiny_clip_text.json");
  for (const auto& [color, rgb] : std::map<std::string, cv::Scalar>{{"red", {255, 0, 0}}, {"blue", {0, 0, 255}}, {"green", {0, 255, 0}}}) {
    clip.setInput(internal::ClipBlob(cv::Mat(40, 50, CV_8UC3, rgb), 32));
    const cv::Mat e = clip.forward();
    ASSERT_EQ(e.total(), 4u);
    const auto top = internal::ZeroShotTop1(std::vector<float>(e.ptr<float>(), e.ptr<float>() + 4), text.heads.at("color"));
    EXPECT_EQ(top.word, color);
    EXPECT_GT(top.probability, 0.99);
  }
}

constexpr double kCameraHeightM = 1.0;  // above the desk top
constexpr double kObjectHeightM = 0.05;
constexpr double kSheetHeightM = 0.002;

PerceptionSetup FixtureSetup() {
  PerceptionSetup setup;
  setup.desk.size_xy_m = {2.0, 1.5};  // wider than the camera sees
  setup.onnx.detector = kFixtures / "tiny_yolov5.onnx";
  setup.onnx.detector_classes = kFixtures / "tiny_classes.txt";
  setup.onnx.clip_image = kFixtures / "tiny_clip_image.onnx";
  setup.onnx.clip_text = kFixtures / "tiny_clip_text.json";
  return setup;
}

// A 640 x 480 camera 1 m above the desk looking straight down, a grey desk, a red square under
// the fixture's first cup (rows 0 and 4) and a blue one under its second cup (row 5), both 5 cm
// tall, and under the book's box (row 3) a grey sheet 2 mm thin: under the 2.5 mm that makes a
// pixel foreground, so that box is anchored through all its pixels.
RgbdFrame DeskFrame(const geometry::Desk& desk) {
  RgbdFrame f;
  auto& k = f.camera.intrinsics;
  k.width = 640, k.height = 480, k.fx = 500, k.fy = 500, k.cx = 319.5, k.cy = 239.5;
  k.znear_m = 0.01, k.zfar_m = 10, k.fovy_deg = 2 * std::atan(240.0 / 500) * 180 / M_PI;
  f.camera.name = "desk_rgbd";
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, -1, 0, 0, 0, -1;  // camera x = world x, camera y = world -y, optical axis = world -z
  f.camera.T_world_cam.linear() = r;
  f.camera.T_world_cam.translation() = Eigen::Vector3d(desk.center_xy_m.x(), desk.center_xy_m.y(), desk.top_z_m + kCameraHeightM);
  f.sim_time_s = 1.5;
  f.rgb = cv::Mat(480, 640, CV_8UC3, cv::Scalar(128, 128, 128));
  f.depth_m = cv::Mat(480, 640, CV_32FC1, cv::Scalar(kCameraHeightM));
  const cv::Rect red(130, 170, 140, 140), blue(525, 365, 70, 70), sheet(410, 0, 100, 130);
  f.rgb(red).setTo(cv::Scalar(255, 0, 0));
  f.rgb(blue).setTo(cv::Scalar(0, 0, 255));
  f.depth_m(red).setTo(kCameraHeightM - kObjectHeightM);
  f.depth_m(blue).setTo(kCameraHeightM - kObjectHeightM);
  f.depth_m(sheet).setTo(kCameraHeightM - kSheetHeightM);
  return f;
}

// Where the centre pixel (u, v) at depth `depth_m` lies on the desk.
Eigen::Vector2d OnDesk(const RgbdFrame& f, double u, double v, double depth_m) {
  return (f.camera.T_world_cam * geometry::Deproject(f.camera.intrinsics, u, v, depth_m)).head<2>();
}

TEST(OnnxPerception, DetectsNamesAndAnchorsTheFixtureObjects) {
  const PerceptionSetup setup = FixtureSetup();
  const auto perception = MakePerception("onnx", setup);
  EXPECT_EQ(perception->name(), "onnx");
  const RgbdFrame frame = DeskFrame(setup.desk);
  const Observation obs = perception->Observe(frame);
  EXPECT_EQ(obs.sim_time_s, 1.5);
  EXPECT_GE(obs.elapsed_ms, 0);
  std::vector<std::string> labels;
  for (const auto& d : obs.detections) labels.push_back(d.label);
  ASSERT_EQ(labels, (std::vector<std::string>{"book", "cup", "cup 2", "pen"}));
  const auto& book = obs.detections[0];
  const auto& cup = obs.detections[1];
  const auto& cup2 = obs.detections[2];
  const auto& pen = obs.detections[3];
  EXPECT_EQ(book.class_name, "book");
  EXPECT_EQ(cup.class_name, "cup");
  EXPECT_EQ(cup2.class_name, "cup");
  EXPECT_EQ(pen.class_name, "pen");
  EXPECT_NEAR(cup.confidence, 0.81, 1e-5);
  EXPECT_NEAR(book.confidence, 0.76, 1e-5);
  EXPECT_NEAR(cup2.confidence, 0.54, 1e-5);
  EXPECT_NEAR(pen.confidence, 0.42, 1e-5);
  // the attribute head: each crop's colour
  EXPECT_EQ(cup.tags.at("color"), "red");
  EXPECT_EQ(pen.tags.at("color"), "red");
  EXPECT_EQ(cup2.tags.at("color"), "blue");
  EXPECT_EQ(book.tags.at("color"), "gray");
  EXPECT_GT(cup.tag_confidence.at("color"), 0.9);
  for (const auto& d : obs.detections) {
    for (const char* head : {"color", "shape", "material"}) {
      ASSERT_TRUE(d.tags.count(head)) << d.label << " " << head;
      EXPECT_GT(d.tag_confidence.at(head), 0) << d.label << " " << head;
      EXPECT_LE(d.tag_confidence.at(head), 1 + 1e-9) << d.label << " " << head;
    }
  }
  // anchoring: the raised squares' pixels, or the whole box of the thin book
  const double top = kCameraHeightM - kObjectHeightM;
  const auto expect_at = [&](const Detection& d, const Eigen::Vector2d& xy) {
    EXPECT_NEAR(d.position_world_m.x(), xy.x(), 0.01) << d.label;
    EXPECT_NEAR(d.position_world_m.y(), xy.y(), 0.01) << d.label;
    EXPECT_NEAR(d.position_world_m.z(), setup.desk.top_z_m, 1e-6) << d.label;
  };
  expect_at(cup, OnDesk(frame, 199.5, 239.5, top));
  expect_at(pen, OnDesk(frame, 199.5, 239.5, top));
  expect_at(cup2, OnDesk(frame, 559.5, 399.5, top));
  expect_at(book, OnDesk(frame, 459.5, 64.5, kCameraHeightM - kSheetHeightM));
  EXPECT_GE(cup.bbox_px[0], 120);
  EXPECT_LE(cup.bbox_px[2], 280);
  EXPECT_GT(cup.pixels, 0);
  EXPECT_GT(cup.footprint.half_extents_m.minCoeff(), 0.05);  // the 140 px square is 27 cm a side on the desk
  // a box whose pixels have no depth return cannot be anchored: it is dropped
  RgbdFrame no_return = frame;
  no_return.depth_m = frame.depth_m.clone();
  no_return.depth_m(cv::Rect(520, 360, 80, 80)).setTo(0);
  labels.clear();
  for (const auto& d : perception->Observe(no_return).detections) labels.push_back(d.label);
  EXPECT_EQ(labels, (std::vector<std::string>{"book", "cup", "pen"}));
  // misuse: a frame of the wrong type
  RgbdFrame grey = frame;
  cv::cvtColor(frame.rgb, grey.rgb, cv::COLOR_RGB2GRAY);
  EXPECT_THROW(perception->Observe(grey), std::invalid_argument);
}

// The InputError of building the backend from `setup`; fails the test when it builds.
InputError BuildError(const PerceptionSetup& setup) {
  try {
    MakePerception("onnx", setup);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "the onnx backend was built";
  return InputError("", "", "");
}

TEST(OnnxPerception, MissingOrMalformedFilesAreInputErrorsNamingThem) {
  const auto dir = TempDir();
  PerceptionSetup setup = FixtureSetup();
  setup.onnx.detector = dir / "no_such.onnx";
  InputError e = BuildError(setup);
  EXPECT_EQ(e.file(), setup.onnx.detector.string());
  EXPECT_EQ(e.field(), "--yolo");
  EXPECT_NE(e.reason().find("no such file"), std::string::npos);

  setup = FixtureSetup();
  setup.onnx.clip_text.clear();
  EXPECT_EQ(BuildError(setup).file(), "--clip-text");

  setup = FixtureSetup();
  setup.onnx.detector = WriteTestFile(dir / "garbage.onnx", "this is not an ONNX model\n");
  e = BuildError(setup);
  EXPECT_EQ(e.file(), setup.onnx.detector.string());
  EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  EXPECT_NE(e.reason().find("OpenCV cannot load it"), std::string::npos) << e.what();

  setup = FixtureSetup();
  setup.onnx.clip_image = WriteTestFile(dir / "empty.onnx", "");
  EXPECT_EQ(BuildError(setup).file(), setup.onnx.clip_image.string());

  // the class names must match the detector's classes
  setup = FixtureSetup();
  setup.onnx.detector_classes = WriteTestFile(dir / "two.txt", "cup\nbook\n");
  e = BuildError(setup);
  EXPECT_EQ(e.file(), setup.onnx.detector_classes.string());
  EXPECT_NE(e.reason().find("scores 3 classes"), std::string::npos) << e.what();
  setup.onnx.detector_classes = WriteTestFile(dir / "gap.txt", "cup\n\nbook\npen\n");
  EXPECT_EQ(BuildError(setup).field(), "line 2");

  // the text embeddings must have the image encoder's dimension
  setup = FixtureSetup();
  setup.onnx.clip_text = WriteTestFile(dir / "three.json", R"({"color": {"red": [1, 0, 0]}, "shape": {"box": [1, 0, 0]},
                                                        "material": {"paper": [0, 1, 0]}})");
  e = BuildError(setup);
  EXPECT_EQ(e.file(), setup.onnx.clip_text.string());
  EXPECT_NE(e.reason().find("gives 4"), std::string::npos) << e.what();

  // models swapped: the detector's output is no CLIP embedding, and the other way round
  setup = FixtureSetup();
  std::swap(setup.onnx.detector, setup.onnx.clip_image);
  EXPECT_EQ(BuildError(setup).file(), setup.onnx.detector.string());

  setup = FixtureSetup();
  setup.onnx.score_threshold = 1.5;
  EXPECT_EQ(BuildError(setup).file(), "onnx.score_threshold");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hitf::perception
