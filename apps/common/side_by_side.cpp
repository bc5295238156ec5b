#include "side_by_side.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "facetrack/core/error.hpp"

namespace fs = std::filesystem;

namespace facetrack::apps {

namespace {

// Landmarks (green), or a note on frames without a face, drawn on a copy of the frame.
cv::Mat draw_landmarks(const cv::Mat& frame, const FrameResult* result) {
  cv::Mat out;
  if (frame.channels() == 1)
    cv::cvtColor(frame, out, cv::COLOR_GRAY2BGR);
  else
    out = frame.clone();
  if (result && result->success) {
    const double radius = std::max(1.0, out.rows / 250.0);
    for (int i = 0; i < result->shape.rows(); ++i)
      cv::circle(out, cv::Point2d(result->shape(i, 0), result->shape(i, 1)), static_cast<int>(radius),
                 cv::Scalar(0, 255, 0), cv::FILLED, cv::LINE_AA);
  } else {
    cv::putText(out, "no face", cv::Point(10, 25), cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(0, 0, 255), 2);
  }
  return out;
}

}  // namespace

SideBySideWriter::SideBySideWriter(fs::path path, const Avatar& avatar, cv::Size frame_size, double fps,
                                   int panel_height, RenderOptions render)
    : path_(std::move(path)), avatar_(avatar), render_(std::move(render)) {
  check_frame_size(path_, frame_size, panel_height);
  render_.size = panel_size_for(frame_size, panel_height);
  render_.validate();
  framing_ = framing_pose(avatar_.neutral(), render_.size, {0, 0, 0}, 0.85);
  held_coefficients_ = Eigen::VectorXd::Zero(avatar_.num_blendshapes());

  writer_ = std::make_unique<VideoFileWriter>(path_, cv::Size(2 * render_.size.width, render_.size.height), fps);
}

cv::Size SideBySideWriter::panel_size_for(cv::Size frame_size, int panel_height) {
  const int height = (panel_height > 0 ? panel_height : frame_size.height) / 2 * 2;
  const int width =
      static_cast<int>(std::lround(frame_size.width * static_cast<double>(height) / frame_size.height)) / 2 * 2;
  return {width, height};
}

void SideBySideWriter::check_frame_size(const fs::path& path, cv::Size frame_size, int panel_height) {
  if (frame_size.width <= 0 || frame_size.height <= 0) throw Error(path.string() + ": no frame size to render at");
  const cv::Size panel = panel_size_for(frame_size, panel_height);
  VideoFileWriter::check_frame_size(path, cv::Size(2 * panel.width, panel.height));
}

SideBySideWriter::~SideBySideWriter() = default;

void SideBySideWriter::write(const cv::Mat& frame, const FrameResult* result) {
  cv::Mat left = draw_landmarks(frame, result);
  if (left.size() != render_.size) cv::resize(left, left, render_.size, 0, 0, cv::INTER_AREA);
  if (result && result->success && !result->coefficients.empty() && std::isfinite(result->coefficients[0])) {
    held_coefficients_ = Eigen::Map<const Eigen::VectorXd>(result->coefficients.data(),
                                                           static_cast<Eigen::Index>(result->coefficients.size()));
    held_rotation_ = result->rotation;
  }
  WeakPerspectivePose pose = framing_pose(avatar_.neutral(), render_.size, held_rotation_, 0.85);
  pose.scale = framing_.scale;
  const cv::Mat right = render_mesh(avatar_.evaluate(held_coefficients_), avatar_.triangles(), pose, render_);
  cv::Mat side;
  cv::hconcat(left, right, side);
  writer_->write(side);
}

void SideBySideWriter::close() {
  writer_->close();
}

}  // namespace facetrack::apps
