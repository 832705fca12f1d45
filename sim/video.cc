#include <unistd.h>

#include <stdexcept>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "sim/sim.h"

namespace hitf::sim {

struct VideoRecorder::Writer {
  cv::VideoWriter writer;
};

VideoRecorder::VideoRecorder(const std::filesystem::path& path, Renderer& renderer, const World& world, std::string camera, double fps)
    : renderer_(renderer), camera_(std::move(camera)), path_(path), writer_(std::make_unique<Writer>()) {
  if (renderer_.backend() == GlBackend::kNone) throw std::runtime_error("a video needs a GL renderer: " + renderer_.description());
  std::error_code ec;
  if (std::filesystem::is_symlink(std::filesystem::symlink_status(path_, ec))) {
    throw InputError(path_.string(), "", "is a link: a video is not written through one (name the file itself)");
  }
  RequireCreatableFile(path_, "a video");
  const auto model = world.Camera(camera_);
  partial_ = path_.parent_path() / ("." + path_.stem().string() + ".partial-" + std::to_string(getpid()) + path_.extension().string());
  writer_->writer.open(partial_.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps,
                       cv::Size(model.intrinsics.width, model.intrinsics.height));
  if (!writer_->writer.isOpened()) {
    std::filesystem::remove(partial_, ec);
    throw std::runtime_error("cannot write the video " + path_.string() + " (OpenCV's VideoWriter could not open it)");
  }
}

VideoRecorder::~VideoRecorder() {
  writer_->writer.release();
  std::error_code ec;
  std::filesystem::rename(partial_, path_, ec);  // replaces a file at path_, never what a link points to
  if (ec) std::filesystem::remove(partial_, ec);
}

void VideoRecorder::Frame(const World& world, const std::vector<std::string>& overlay) {
  const sim::Frame f = renderer_.Render(world, camera_, {true, false, false});
  cv::Mat bgr;
  cv::cvtColor(f.rgb, bgr, cv::COLOR_RGB2BGR);
  if (!overlay.empty()) {
    constexpr int kLine = 18;
    const int band = int(overlay.size()) * kLine + 8;
    cv::Mat top = bgr(cv::Rect(0, 0, bgr.cols, std::min(band, bgr.rows)));
    top *= 0.35;  // darkened, so that the text reads over any scene
    for (size_t i = 0; i < overlay.size(); ++i) {
      cv::putText(bgr, overlay[i], cv::Point(8, 4 + kLine * int(i + 1) - 4), cv::FONT_HERSHEY_SIMPLEX, 0.48, cv::Scalar(255, 255, 255), 1,
                  cv::LINE_AA);
    }
  }
  writer_->writer.write(bgr);
  ++frames_;
}

}  // namespace hitf::sim
