// The contract every perception backend keeps, on a rendered frame of the default desk (with the
// camera's depth errors): detections sorted by unique labels, positions on the desk inside the
// object's true footprint, boxes inside the image, confidences in (0, 1]. Plus the embedded
// backend's floor on this desk and the factory's errors.
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <set>

#include <gtest/gtest.h>

#include "harness/episode.h"
#include "perception/perception.h"
#include "sim/sim.h"

namespace hitf::perception {
namespace {

namespace fs = std::filesystem;

struct Desk {
  sim::World world;
  sim::Frame frame;
  cv::Mat clean_depth;
};

Desk RenderedDesk(const std::string& lighting = "bright") {
  static const auto manifest = sim::SceneManifest::Resolve("desk_default");
  static const auto library = sim::ObjectLibrary::LoadDefault();
  sim::WorldOptions wo;
  wo.seed = 11;
  wo.lighting = lighting;
  Desk d{sim::World::Build(manifest, library, wo), {}, {}};
  auto renderer = sim::Renderer::Create(d.world, sim::GlBackendFromEnvironment());
  d.frame = renderer->Render(d.world, "desk_rgbd", {true, true, true});
  d.clean_depth = d.frame.depth_m.clone();
  sim::DepthNoise({}, 5).Apply(d.world, d.frame);
  return d;
}

PerceptionSetup SetupFor(const std::string& backend, Desk& desk) {
  PerceptionSetup setup;
  setup.desk = desk.world.manifest().desk;
  if (backend == "oracle") setup.truth = harness::OracleTruthOf(desk.world, [&desk] { return TruthFrame{desk.frame.labels, desk.clean_depth}; });
  return setup;
}

RgbdFrame FrameOf(const Desk& d) { return {d.frame.camera, d.frame.sim_time_s, d.frame.rgb, d.frame.depth_m}; }

class PerceptionContract : public testing::TestWithParam<std::string> {};

TEST_P(PerceptionContract, DetectionsAreSortedUniqueOnTheDeskAndInsideTheImage) {
  Desk desk = RenderedDesk();
  ASSERT_FALSE(desk.frame.rgb.empty()) << "no GL renderer (Mesa is a setup dependency)";
  auto perception = MakePerception(GetParam(), SetupFor(GetParam(), desk));
  EXPECT_EQ(perception->name(), GetParam());
  const Observation obs = perception->Observe(FrameOf(desk));
  EXPECT_EQ(obs.sim_time_s, desk.frame.sim_time_s);
  ASSERT_GE(obs.detections.size(), 8u);
  std::set<std::string> labels;
  const auto footprints = desk.world.FootprintsOnDesk();
  int inside_truth = 0;
  for (size_t i = 0; i < obs.detections.size(); ++i) {
    const Detection& d = obs.detections[i];
    if (i) {
      EXPECT_LT(obs.detections[i - 1].label, d.label);
    }
    EXPECT_TRUE(labels.insert(d.label).second) << d.label;
    EXPECT_FALSE(d.class_name.empty());
    for (const char* tag : {"color", "shape", "material"}) {
      EXPECT_TRUE(d.tags.count(tag)) << d.label << " lacks " << tag;
      EXPECT_GT(d.tag_confidence.at(tag), 0) << d.label;
      EXPECT_LE(d.tag_confidence.at(tag), 1) << d.label;
    }
    EXPECT_GT(d.confidence, 0);
    EXPECT_LE(d.confidence, 1);
    EXPECT_TRUE(desk.world.manifest().desk.Contains(d.position_world_m.x(), d.position_world_m.y())) << d.label;
    EXPECT_DOUBLE_EQ(d.position_world_m.z(), desk.world.manifest().desk.top_z_m);
    EXPECT_GE(d.bbox_px[0], 0);
    EXPECT_LE(d.bbox_px[0], d.bbox_px[2]);
    EXPECT_LT(d.bbox_px[3], desk.frame.rgb.rows);
    EXPECT_GT(d.pixels, 0);
    for (const auto& [name, f] : footprints) inside_truth += f.Contains(d.position_world_m.head<2>(), 0.005);
  }
  EXPECT_GE(inside_truth, int(obs.detections.size()) - 1);
}

INSTANTIATE_TEST_SUITE_P(Backends, PerceptionContract, testing::Values("embedded", "oracle"));

// the shipped model on the default desk: most objects named with the right class word and colour
// (a floor that fails if the model or its input layout break, far below the eval's figures)
TEST(EmbeddedPerception, NamesMostOfTheDefaultDesk) {
  Desk desk = RenderedDesk();
  ASSERT_FALSE(desk.frame.rgb.empty()) << "no GL renderer (Mesa is a setup dependency)";
  auto perception = MakePerception("embedded", SetupFor("embedded", desk));
  const Observation obs = perception->Observe(FrameOf(desk));
  int right_class = 0, right_color = 0;
  for (const auto& [name, f] : desk.world.FootprintsOnDesk()) {
    const auto truth = harness::ObjectTruthOf(desk.world.library().Get(name));
    for (const auto& d : obs.detections) {
      if (!f.Contains(d.position_world_m.head<2>(), 0.01)) continue;
      right_class += d.class_name == truth.class_name;
      right_color += d.tags.at("color") == truth.color;
      break;
    }
  }
  EXPECT_GE(right_class, 8);
  EXPECT_GE(right_color, 8);
}

fs::path TempDir(const std::string& tag) {
  auto dir = fs::temp_directory_path() / ("hitf_perception_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string ErrorOf(const std::string& backend, const PerceptionSetup& setup) {
  try {
    MakePerception(backend, setup);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(PerceptionFactory, BadBackendsAndModelFilesAreInputErrorsNamingThem) {
  PerceptionSetup setup;
  EXPECT_NE(ErrorOf("yolo", setup).find("valid: embedded, onnx, oracle"), std::string::npos);
  EXPECT_NE(ErrorOf("oracle", setup).find("ground truth"), std::string::npos);
  EXPECT_EQ(DefaultPerceptionBackend(), "embedded");
  // a model folder without a manifest, with a bad vocabulary, with a model of the wrong shape
  const fs::path dir = TempDir("models");
  setup.models_dir = dir;
  EXPECT_NE(ErrorOf("embedded", setup).find((dir / "manifest.json").string()), std::string::npos);
  const fs::path shipped = DataRoot() / "assets/models/perception";
  fs::copy_file(shipped / "manifest.json", dir / "manifest.json");
  fs::copy_file(shipped / "perception.onnx", dir / "perception.onnx");
  std::ofstream(dir / "vocab.json") << R"({"class": ["cup"], "color": ["red"], "shape": ["round"], "material": ["glass"]})";
  EXPECT_NE(ErrorOf("embedded", setup).find("\"background\""), std::string::npos);
  std::ofstream(dir / "vocab.json") << R"({"class": ["background", "cup"], "color": ["red"], "shape": ["round"], "material": ["glass"]})";
  const std::string wrong = ErrorOf("embedded", setup);
  EXPECT_NE(wrong.find("perception.onnx"), std::string::npos) << wrong;
  EXPECT_NE(wrong.find("vocab.json lists 2"), std::string::npos) << wrong;
  fs::copy_file(shipped / "vocab.json", dir / "vocab.json", fs::copy_options::overwrite_existing);
  // weights overwritten with NaN: the manifest's digest refuses the file; without a digest (a
  // model of one's own), the dry run does
  std::string bytes;
  {
    std::ifstream in(shipped / "perception.onnx", std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  std::fill(bytes.begin() + long(bytes.size() / 2), bytes.begin() + long(bytes.size() / 2 + 4096), char(0xFF));
  std::ofstream(dir / "perception.onnx", std::ios::binary) << bytes;
  EXPECT_NE(ErrorOf("embedded", setup).find("manifest.json: sha256"), std::string::npos) << ErrorOf("embedded", setup);
  auto manifest = ReadJsonFile(shipped / "manifest.json");
  manifest.erase("sha256");
  std::ofstream(dir / "manifest.json") << manifest.dump();
  EXPECT_NE(ErrorOf("embedded", setup).find("NaN or infinite outputs"), std::string::npos) << ErrorOf("embedded", setup);
  // a manifest whose input shape is not the backend's
  manifest["input"]["shape"] = {-1, 3, 64, 64};
  std::ofstream(dir / "manifest.json") << manifest.dump();
  EXPECT_NE(ErrorOf("embedded", setup).find("input.shape"), std::string::npos) << ErrorOf("embedded", setup);
  manifest["input"]["shape"] = {-1, 6, 64, 64};
  std::ofstream(dir / "manifest.json") << manifest.dump();
  std::ofstream(dir / "perception.onnx") << "not a model";
  EXPECT_NE(ErrorOf("embedded", setup).find("OpenCV DNN cannot read it"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hitf::perception
