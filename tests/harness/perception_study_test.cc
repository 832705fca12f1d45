// Randomized desks for perception: the dataset's files agree with each other, the recognition
// study scores the oracle as perfect, the training tool makes a model the embedded backend loads,
// and `hitf perceive` prints detections.
#include <unistd.h>

#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "common/common.h"
#include "harness/studies/perception_study.h"
#include "sim/sim.h"
#include "tests/harness/run_command.h"

#include "tests/test_files.h"

namespace hitf::harness {
namespace {

namespace fs = std::filesystem;

size_t LinesOf(const fs::path& path) {
  std::ifstream in(path);
  size_t n = 0;
  for (std::string line; std::getline(in, line);) n += !line.empty();
  return n;
}

TEST(Dataset, WritesImagesYoloCocoAndCropsThatAgree) {
  const fs::path dir = testing_files::TestTempDir("perception_study");
  DatasetOptions o;
  o.frames = 4;
  o.seed = 3;
  o.out = dir / "ds";
  const auto manifest = WriteDataset(o);
  const auto coco = ReadJsonFile(o.out / "annotations.json");
  ASSERT_EQ(coco["images"].size(), 4u);
  size_t yolo_lines = 0;
  for (int f = 0; f < 4; ++f) {
    char stem[16];
    std::snprintf(stem, sizeof stem, "%06d", f);
    const cv::Mat rgb = cv::imread((o.out / "images" / (std::string(stem) + ".png")).string());
    const cv::Mat depth = cv::imread((o.out / "depth" / (std::string(stem) + ".png")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(rgb.size(), cv::Size(640, 480));
    ASSERT_EQ(depth.type(), CV_16UC1);
    std::ifstream labels(o.out / "labels" / (std::string(stem) + ".txt"));
    int cls;
    double cx, cy, w, h;
    while (labels >> cls >> cx >> cy >> w >> h) {
      ++yolo_lines;
      EXPECT_GE(cls, 0);
      EXPECT_LT(cls, int(coco["categories"].size()));
      EXPECT_TRUE(cx > 0 && cx < 1 && cy > 0 && cy < 1 && w > 0 && w < 1 && h > 0 && h < 1);
    }
  }
  EXPECT_GE(yolo_lines, 12u);  // 3 to 12 objects a desk
  EXPECT_EQ(coco["annotations"].size(), yolo_lines);
  EXPECT_EQ(manifest["annotations"].get<size_t>(), yolo_lines);
  for (const auto& a : coco["annotations"]) {
    EXPECT_FALSE(a["segmentation"].empty());
    EXPECT_TRUE(a["attributes"].contains("material"));
  }
  EXPECT_EQ(coco["images"][0]["K"][0][0].get<double>(), coco["images"][0]["K"][1][1].get<double>());
  // the crops: one jsonl line per array row, most of them objects
  const size_t crops = LinesOf(o.out / "crops/crops.jsonl");
  EXPECT_EQ(crops, manifest["crops"].get<size_t>());
  EXPECT_GE(crops, yolo_lines * 8 / 10);
  EXPECT_EQ(fs::file_size(o.out / "crops/crops.npy"), 128 + crops * 6 * 64 * 64);
  const auto vocab = ReadJsonFile(o.out / "crops/vocab.json");
  EXPECT_EQ(vocab["class"][0], "background");
  // the same seed gives the same labels
  DatasetOptions again = o;
  again.out = dir / "ds2";
  WriteDataset(again);
  EXPECT_EQ(ReadJsonFile(again.out / "annotations.json")["annotations"], coco["annotations"]);
  fs::remove_all(dir);
}

TEST(PerceptionEval, TheOracleScoresPerfectlyOnBothLightings) {
  const fs::path dir = testing_files::TestTempDir("perception_study");
  PerceptionEvalOptions o;
  o.frames = 3;
  o.perception = "oracle";
  o.out = dir / "eval";
  const auto eval = EvaluatePerception(o);
  for (const char* lighting : {"bright", "dim"}) {
    const auto& s = eval["lighting"][lighting];
    EXPECT_GE(s["objects"].get<int>(), 9);
    EXPECT_EQ(s["precision"].get<double>(), 1.0) << lighting;
    EXPECT_EQ(s["recall"].get<double>(), 1.0) << lighting;
    EXPECT_EQ(s["attribute_accuracy"]["material"].get<double>(), 1.0);
    EXPECT_LT(s["position_error_m"]["median"].get<double>(), 0.01);
  }
  EXPECT_TRUE(fs::exists(o.out / "confusion_dim.csv"));
  EXPECT_GE(LinesOf(o.out / "pr_curve.csv"), 19u);
  EXPECT_NE(PerceptionEvalMarkdown(eval).find("| bright |"), std::string::npos);
  fs::remove_all(dir);
}

// the resolution study: the desk camera rendered at another size than the scene's, recorded in
// eval.json; a size that is not WxH of 64 to 4096 pixels is a usage error
TEST(PerceptionEval, RendersTheDeskCameraAtTheSizeAskedFor) {
  const fs::path dir = testing_files::TestTempDir("perception_size");
  PerceptionEvalOptions o;
  o.frames = 1;
  o.lighting = {"bright"};
  o.perception = "oracle";
  o.desk.desk_camera_size = std::array<int, 2>{320, 240};
  o.out = dir / "eval";
  const auto eval = EvaluatePerception(o);
  EXPECT_EQ(eval["desk_camera_size"], nlohmann::json::array({320, 240}));
  EXPECT_EQ(eval["lighting"]["bright"]["recall"].get<double>(), 1.0);
  std::string out;
  for (const char* bad : {"12x3", "640", "640x", "x480", "640x480x2", "-64x64", "99999x64"}) {
    out.clear();
    EXPECT_EQ(RunCommand(std::string(HITF_BINARY) + " perception-eval --desk-camera-size " + bad + " --out " + (dir / "bad").string(), out), 2) << bad;
    EXPECT_NE(out.find("--desk-camera-size"), std::string::npos) << out;
  }
  EXPECT_FALSE(fs::exists(dir / "bad"));
  fs::remove_all(dir);
}

// tools/train_perception on a few frames: the tool works end to end and its model loads (CI does
// not retrain the shipped model)
TEST(TrainPerception, ATinyModelTrainsAndTheEmbeddedBackendLoadsIt) {
  const fs::path dir = testing_files::TestTempDir("perception_study");
  DatasetOptions o;
  o.frames = 6;
  o.seed = 5;
  o.out = dir / "ds";
  WriteDataset(o);
  std::string out;
  const int rc = RunCommand("/usr/bin/python3 " + (DataRoot() / "tools/train_perception").string() + " --data " + o.out.string() +
                                " --out " + (dir / "model").string() + " --epochs 1 --threads 1",
                            out);
  ASSERT_EQ(rc, 0) << out;
  const auto manifest = ReadJsonFile(dir / "model/manifest.json");
  EXPECT_EQ(manifest["data"][0]["seed"], 5);
  EXPECT_EQ(manifest["epochs"], 1);
  perception::PerceptionSetup setup;
  setup.desk = sim::SceneManifest::Resolve("desk_default").desk;
  setup.models_dir = dir / "model";
  EXPECT_EQ(perception::MakePerception("embedded", setup)->name(), "embedded");
  // a bad dataset is an error naming the file
  std::ofstream(o.out / "crops/crops.jsonl", std::ios::app) << "{\"frame\": 1}\n";
  out.clear();
  EXPECT_EQ(RunCommand("/usr/bin/python3 " + (DataRoot() / "tools/train_perception").string() + " --data " + o.out.string() +
                           " --out " + (dir / "model2").string() + " --epochs 1",
                       out),
            2);
  EXPECT_NE(out.find("crops.jsonl"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "model2/perception.onnx"));
  fs::remove_all(dir);
}

TEST(PerceiveCommand, PrintsDetectionsBesideTheTruth) {
  std::string out;
  ASSERT_EQ(RunCommand(std::string(HITF_BINARY) + " perceive --objects cup_white_ceramic,book_red_paper --seed 2 --perception oracle --json", out), 0) << out;
  const auto json = nlohmann::json::parse(out.substr(out.find('{')));
  ASSERT_EQ(json["detections"].size(), 2u);
  for (const char* key : {"label", "class", "tags", "position_world_m", "bbox_px", "confidence"}) EXPECT_TRUE(json["detections"][0].contains(key)) << key;
  EXPECT_EQ(json["truth"].size(), 2u);
  for (const char* key : {"name", "class", "tags", "position_world_m", "footprint"}) EXPECT_TRUE(json["truth"][0].contains(key)) << key;
  EXPECT_EQ(json["truth"][0]["footprint"]["half_extents_m"].size(), 2u);
  out.clear();
  EXPECT_EQ(RunCommand(std::string(HITF_BINARY) + " perceive --perception embedded --yolo x.onnx", out), 2);
  EXPECT_NE(out.find("--yolo is for --perception onnx"), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(RunCommand(std::string(HITF_BINARY) + " perceive --perception-models /nonexistent/models", out), 2);
  EXPECT_NE(out.find("/nonexistent/models/manifest.json"), std::string::npos) << out;
}

}  // namespace
}  // namespace hitf::harness
