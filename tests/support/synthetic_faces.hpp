#pragma once
// Synthetic labelled faces whose truth is known exactly: shapes drawn from a shape model,
// rendered as dark blobs at the landmarks on a noisy background. Patch experts trained on them
// learn blob detectors, so a fit from near the truth must land on the blobs.

#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "facetrack/core/dataset.hpp"
#include "facetrack/models/shape_model.hpp"

namespace facetrack::testing {

inline cv::Mat render_blob_face(const Shape2D& shape, cv::Size size, std::mt19937& rng) {
  cv::Mat image(size, CV_8U);
  cv::randu(image, 150, 190);
  cv::GaussianBlur(image, image, cv::Size(5, 5), 1.5);
  for (int i = 0; i < shape.rows(); ++i)
    cv::circle(image, cv::Point(cvRound(shape(i, 0) * 4), cvRound(shape(i, 1) * 4)), 6, cv::Scalar(40), cv::FILLED,
               cv::LINE_AA, 2);
  cv::GaussianBlur(image, image, cv::Size(3, 3), 0.8);
  (void)rng;
  return image;
}

// `n` faces from `model`: random parameters within +-1.5 sd, inter-ocular ~ 50-70 px, small
// rotations, in 240 x 240 images.
inline std::vector<LabelledImage> synthetic_blob_faces(const ShapeModel& model, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<LabelledImage> items;
  for (int k = 0; k < n; ++k) {
    Eigen::VectorXd p(model.num_modes());
    for (int i = 0; i < p.size(); ++i) p(i) = 1.5 * u(rng) * std::sqrt(model.eigenvalues()(i));
    const auto pose =
        SimilarityTransform::from_scale_rotation(70 + 10 * u(rng), 0.15 * u(rng), 120 + 8 * u(rng), 125 + 8 * u(rng));
    LabelledImage item;
    item.name = "blob" + std::to_string(k);
    item.shape = model.instance(p, pose);
    item.image = render_blob_face(item.shape, cv::Size(240, 240), rng);
    items.push_back(std::move(item));
  }
  return items;
}

}  // namespace facetrack::testing
