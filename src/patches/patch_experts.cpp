#include "facetrack/patch_experts.hpp"

#include <cassert>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "cross_correlation.hpp"
#include "facetrack/error.hpp"
#include "facetrack/model_file.hpp"

namespace facetrack {

namespace {
const SectionTag kPatchTag = make_tag("PTCH");
}

void normalise_patch(cv::Mat& patch) {
  assert(patch.type() == CV_32F);
  patch -= cv::mean(patch)[0];
  const double norm = cv::norm(patch);
  if (norm > 1e-9)
    patch /= norm;
  else
    patch.setTo(0);
}

PatchExperts::PatchExperts(int patch_size, std::vector<PatchScale> scales)
    : patch_size_(patch_size), scales_(std::move(scales)) {
  assert(patch_size_ % 2 == 1);
}

ResponseMap PatchExperts::response(const cv::Mat& frame_image, int s, int landmark, const Eigen::Vector2d& centre,
                                   int window) const {
  assert(window % 2 == 1);
  const PatchExpert& expert = scale(s).experts.at(static_cast<std::size_t>(landmark));
  const int side = window + patch_size_ - 1;
  cv::Mat region;
  cv::getRectSubPix(frame_image, cv::Size(side, side),
                    cv::Point2f(static_cast<float>(centre.x()), static_cast<float>(centre.y())), region, CV_32F);
  ResponseMap map;
  detail::normalised_cross_correlation(region, expert.weights, map.probability);
  // Calibrated probability, eq. 3. (A plain loop: cv::Mat::forEach would hand these few
  // hundred values to OpenCV's thread pool, which costs more than the work.)
  const float alpha = static_cast<float>(expert.alpha), beta = static_cast<float>(expert.beta);
  for (int r = 0; r < map.probability.rows; ++r) {
    float* row = map.probability.ptr<float>(r);
    for (int c = 0; c < map.probability.cols; ++c) row[c] = 1.0f / (1.0f + std::exp(-(alpha * row[c] + beta)));
  }
  const double half = (window - 1) / 2.0;
  map.origin = centre - Eigen::Vector2d(half, half);
  return map;
}

void PatchExperts::write(ModelFile& file) const {
  ByteWriter out;
  out.i32(patch_size_);
  out.u32(static_cast<std::uint32_t>(scales_.size()));
  for (const auto& s : scales_) {
    out.f64(s.frame.inter_ocular);
    out.f64(s.frame.model_to_frame.a);
    out.f64(s.frame.model_to_frame.b);
    out.f64(s.frame.model_to_frame.tx);
    out.f64(s.frame.model_to_frame.ty);
    out.i32(s.frame.size.width);
    out.i32(s.frame.size.height);
    out.u32(static_cast<std::uint32_t>(s.experts.size()));
    for (const auto& e : s.experts) {
      Eigen::MatrixXf w(patch_size_, patch_size_);
      for (int r = 0; r < patch_size_; ++r)
        for (int c = 0; c < patch_size_; ++c) w(r, c) = e.weights.at<float>(r, c);
      out.matrix_f32(w);
      out.f64(e.alpha);
      out.f64(e.beta);
    }
  }
  file.add(kPatchTag, kSectionVersion, out);
}

PatchExperts PatchExperts::read(const ModelFile& file) {
  ByteReader in = file.reader(kPatchTag, kSectionVersion);
  const int patch_size = in.i32();
  if (patch_size < 3 || patch_size > 63 || patch_size % 2 == 0) in.fail("corrupt (bad patch size)");
  const std::uint32_t count = in.u32();
  if (count == 0 || count > 16) in.fail("corrupt (bad number of scales)");
  std::vector<PatchScale> scales(count);
  for (auto& s : scales) {
    s.frame.inter_ocular = in.f64();
    s.frame.model_to_frame.a = in.f64();
    s.frame.model_to_frame.b = in.f64();
    s.frame.model_to_frame.tx = in.f64();
    s.frame.model_to_frame.ty = in.f64();
    s.frame.size.width = in.i32();
    s.frame.size.height = in.i32();
    if (s.frame.size.width <= 0 || s.frame.size.height <= 0 || s.frame.size.width > 4096 ||
        s.frame.size.height > 4096 || !(s.frame.inter_ocular > 0))
      in.fail("corrupt (bad reference frame)");
    const std::uint32_t experts = in.u32();
    if (experts == 0 || experts > 1000) in.fail("corrupt (bad number of landmarks)");
    s.experts.resize(experts);
    for (auto& e : s.experts) {
      const Eigen::MatrixXf w = in.matrix_f32();
      if (w.rows() != patch_size || w.cols() != patch_size) in.fail("corrupt (patch expert of the wrong size)");
      e.weights = cv::Mat(patch_size, patch_size, CV_32F);
      for (int r = 0; r < patch_size; ++r)
        for (int c = 0; c < patch_size; ++c) e.weights.at<float>(r, c) = w(r, c);
      e.alpha = in.f64();
      e.beta = in.f64();
    }
    if (s.experts.size() != scales.front().experts.size()) in.fail("corrupt (scales with different landmark counts)");
  }
  in.expect_end();
  return PatchExperts(patch_size, std::move(scales));
}

}  // namespace facetrack
