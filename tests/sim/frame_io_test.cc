#include <opencv2/imgcodecs.hpp>

#include "tests/sim/sim_fixture.h"

namespace hitf::sim {
namespace {

TEST(FrameIo, WritesAllFilesWithMillimetreDepthAndNpy) {
  Frame f;
  f.camera.name = "test";
  f.camera.intrinsics.width = 4;
  f.camera.intrinsics.height = 3;
  f.camera.intrinsics.fx = f.camera.intrinsics.fy = 2;
  f.rgb = cv::Mat(3, 4, CV_8UC3, cv::Scalar(10, 20, 30));
  f.depth_m = cv::Mat(3, 4, CV_32FC1, cv::Scalar(1.2346f));
  f.depth_m.at<float>(0, 0) = 0;
  f.labels = cv::Mat(3, 4, CV_32SC1, cv::Scalar(1));
  const auto dir = testing::TempDir() / "out";
  WriteFrameFiles(f, {"background", "thing"}, dir);
  for (const char* file : {"rgb.png", "depth.png", "depth.npy", "seg.png", "seg.json", "camera.json"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / file)) << file;
  }
  const cv::Mat mm = cv::imread((dir / "depth.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(mm.type(), CV_16UC1);
  EXPECT_EQ(mm.at<uint16_t>(1, 1), 1235);
  EXPECT_EQ(mm.at<uint16_t>(0, 0), 0);
  const cv::Mat rgb = cv::imread((dir / "rgb.png").string());  // BGR on disk order
  EXPECT_EQ(rgb.at<cv::Vec3b>(0, 0), cv::Vec3b(30, 20, 10));

  const std::string npy = testing::ReadFile(dir / "depth.npy");
  ASSERT_GT(npy.size(), 10u);
  EXPECT_EQ(npy.substr(1, 5), "NUMPY");
  const size_t header_len = uint8_t(npy[8]) | (uint8_t(npy[9]) << 8);
  EXPECT_EQ((10 + header_len) % 64, 0u);
  EXPECT_NE(npy.find("'shape': (3, 4)"), std::string::npos);
  EXPECT_EQ(npy.size(), 10 + header_len + 12 * sizeof(float));
  float last;
  std::memcpy(&last, npy.data() + npy.size() - 4, 4);
  EXPECT_FLOAT_EQ(last, 1.2346f);

  const auto seg = ReadJsonFile(dir / "seg.json");
  EXPECT_EQ(seg["labels"]["1"], "thing");
  EXPECT_EQ(seg["pixels"]["thing"], 12);
  const auto cam = ReadJsonFile(dir / "camera.json");
  EXPECT_EQ(cam["K"][0][0], 2.0);
  EXPECT_EQ(cam["width"], 4);
}

}  // namespace
}  // namespace hitf::sim
