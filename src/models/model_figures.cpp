#include "facetrack/models/model_figures.hpp"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "facetrack/models/texture_model.hpp"

namespace facetrack {

namespace {

cv::Point zoomed(double x, double y, int zoom) {
  return {cvRound((x + 0.5) * zoom), cvRound((y + 0.5) * zoom)};
}

// A texture (normalised values, roughly -3..3) as an 8-bit BGR tile on a mid-grey ground.
cv::Mat texture_tile(const TextureModel& model, const Eigen::VectorXf& texture, int zoom) {
  cv::Mat frame = model.to_frame_image(texture);
  cv::Mat grey;
  frame.convertTo(grey, CV_8U, 40.0, 128.0);
  grey.setTo(cv::Scalar(90), ~model.mask_image());
  cv::Mat big, bgr;
  cv::resize(grey, big, cv::Size(), zoom, zoom, cv::INTER_NEAREST);
  cv::cvtColor(big, bgr, cv::COLOR_GRAY2BGR);
  return bgr;
}

}  // namespace

cv::Mat draw_shape_figure(const TextureModel& model, int zoom) {
  const auto& warp = model.warp();
  const cv::Size size(warp.frame_size().width * zoom, warp.frame_size().height * zoom);
  cv::Mat figure(size, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::Mat inside, mask;
  cv::resize(warp.inside_mask(), inside, size, 0, 0, cv::INTER_NEAREST);
  cv::resize(model.mask_image(), mask, size, 0, 0, cv::INTER_NEAREST);
  figure.setTo(cv::Scalar(235, 235, 235), inside);
  figure.setTo(cv::Scalar(250, 200, 150), mask);
  const auto& ref = warp.reference();
  for (const auto& t : warp.triangles()) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      cv::line(figure, zoomed(ref(a, 0), ref(a, 1), zoom), zoomed(ref(b, 0), ref(b, 1), zoom),
               cv::Scalar(120, 120, 120), 1, cv::LINE_AA);
    }
  }
  for (int i = 0; i < ref.rows(); ++i)
    cv::circle(figure, zoomed(ref(i, 0), ref(i, 1), zoom), std::max(2, zoom / 2), cv::Scalar(40, 40, 220), cv::FILLED,
               cv::LINE_AA);
  return figure;
}

cv::Mat draw_texture_figure(const TextureModel& model, int modes, int zoom) {
  modes = std::min(modes, model.num_modes());
  std::vector<cv::Mat> rows;
  const cv::Mat mean_tile = texture_tile(model, model.mean(), zoom);
  const cv::Mat blank(mean_tile.size(), CV_8UC3, cv::Scalar(255, 255, 255));
  rows.push_back([&] {
    cv::Mat row;
    cv::hconcat(std::vector<cv::Mat>{blank, mean_tile, blank}, row);
    return row;
  }());
  for (int m = 0; m < modes; ++m) {
    Eigen::VectorXf c = Eigen::VectorXf::Zero(m + 1);
    const float sd = std::sqrt(model.eigenvalues()(m));
    c(m) = -2.0f * sd;
    const cv::Mat minus = texture_tile(model, model.instance(c), zoom);
    c(m) = 2.0f * sd;
    const cv::Mat plus = texture_tile(model, model.instance(c), zoom);
    cv::Mat row;
    cv::hconcat(std::vector<cv::Mat>{minus, mean_tile, plus}, row);
    rows.push_back(row);
  }
  cv::Mat figure;
  cv::vconcat(rows, figure);
  return figure;
}

}  // namespace facetrack
