#include <catch2/catch.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "facetrack/core/dataset.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/label_offset.hpp"
#include "facetrack/core/landmarks.hpp"
#include "test_data.hpp"

using namespace facetrack;

namespace {

constexpr int kWidth = 161, kHeight = 160;

// A face whose content is exactly its own mirror image: blurred noise made symmetric about the
// middle column x = (W - 1) / 2, and 68 points symmetric about it (each mirror pair at (x, y)
// and (W - 1 - x, y), the points on the axis on it; the outer eye corners always 80 px apart).
// Then every label is moved `label_offset` px right of its content.
LabelledImage symmetric_face(double label_offset, std::mt19937& rng) {
  cv::Mat noise(kHeight, kWidth, CV_32F);
  cv::randn(noise, 0.0, 1.0);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 2.0);
  cv::Mat flipped;
  cv::flip(noise, flipped, 1);
  cv::Mat symmetric = noise + flipped;
  cv::normalize(symmetric, symmetric, 20, 235, cv::NORM_MINMAX);
  LabelledImage face;
  symmetric.convertTo(face.image, CV_8U);
  std::uniform_real_distribution<double> x(20.0, 75.0), y(20.0, 140.0);
  const auto& mirror_of = ibug68::mirror_index();
  face.shape = Shape2D::Zero(68, 2);
  for (int i = 0; i < 68; ++i) {
    const int m = mirror_of[i];
    if (m < i) continue;
    const double px = i == ibug68::kRightEyeOuter ? 40.0 : x(rng), py = y(rng);
    face.shape.row(i) << (m == i ? (kWidth - 1) / 2.0 : px), py;
    face.shape.row(m) << (kWidth - 1) - face.shape(i, 0), py;
  }
  face.shape.col(0).array() += label_offset;
  return face;
}

std::vector<LabelledImage> symmetric_faces(double label_offset, int count) {
  std::mt19937 rng(11);
  std::vector<LabelledImage> faces;
  for (int k = 0; k < count; ++k) faces.push_back(symmetric_face(label_offset, rng));
  return faces;
}

}  // namespace

TEST_CASE("mirroring with the labels' x offset puts the mirrored labels where the flipped content's belong") {
  std::mt19937 rng(3);
  const LabelledImage face = symmetric_face(0.7, rng);
  const auto [flipped, mirrored] = mirror(face.image, face.shape, 0.7);
  // The content is symmetric, so the flipped photo is the photo: its labels are the photo's own.
  CHECK(cv::norm(flipped, face.image, cv::NORM_INF) == 0.0);
  CHECK((mirrored - face.shape).cwiseAbs().maxCoeff() < 1e-9);
  // Without the offset the mirrored labels land twice the offset left of where they belong.
  const Shape2D plain = mirror_shape(face.shape, kWidth);
  CHECK((face.shape.col(0) - plain.col(0)).array().mean() == Approx(1.4));
}

TEST_CASE("the labels' x offset is measured on faces of known offset") {
  for (const double offset : {0.0, 0.8, -0.55, 1.3}) {
    CAPTURE(offset);
    const LabelOffsetEstimate estimate = measure_label_x_offset(symmetric_faces(offset, 40));
    CHECK(estimate.measured());
    CHECK(estimate.faces == 40);
    CHECK(estimate.inside_range);
    CHECK(estimate.x_offset == Approx(offset).margin(0.05));
  }
}

TEST_CASE("an offset beyond the searched range is reported as such") {
  LabelOffsetOptions options;
  options.max_offset = 1.0;
  const LabelOffsetEstimate estimate = measure_label_x_offset(symmetric_faces(1.6, 30), options);
  CHECK(estimate.measured());
  CHECK_FALSE(estimate.inside_range);
  CHECK(estimate.x_offset == Approx(1.0));
}

TEST_CASE("too few usable faces measure nothing, and bad options are refused") {
  std::vector<LabelledImage> faces = symmetric_faces(0.5, 10);
  CHECK_FALSE(measure_label_x_offset(faces).measured());
  faces = symmetric_faces(0.5, 30);
  for (auto& face : faces) face.image.release();  // images not loaded: not usable
  CHECK_FALSE(measure_label_x_offset(faces).measured());
  LabelOffsetOptions options;
  options.step = 0.0;
  CHECK_THROWS_AS(measure_label_x_offset(faces, options), Error);
  options = {};
  options.min_faces = options.max_faces + 1;
  CHECK_THROWS_AS(measure_label_x_offset(faces, options), Error);
}

TEST_CASE("300-W's photos in ../shared are labelled about a pixel right of their content", "[shared]") {
  FACETRACK_REQUIRE_SHARED(folder, "data/300w-train");
  DatasetOptions options;
  options.directory = folder;
  options.list_file = folder.parent_path() / "300w-train-dev.txt";
  const Dataset dev = load_dataset(options);
  const LabelOffsetEstimate estimate = measure_label_x_offset(dev.items);
  CHECK(estimate.faces >= 100);
  CHECK(estimate.inside_range);
  // The fit split's 1,812 photos give 0.97 px (docs/results.md); the dev split's 200 agree.
  CHECK(estimate.x_offset > 0.6);
  CHECK(estimate.x_offset < 1.3);
}
