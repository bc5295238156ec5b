#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include "facetrack/core/dataset.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/models/shape_model_training.hpp"
#include "facetrack/models/texture_model_training.hpp"
#include "model_fixtures.hpp"
#include "test_data.hpp"

using namespace facetrack;
using namespace facetrack::testing;

namespace {

// Synthetic faces: the shape's eye and lip regions painted dark with random contrast, on a
// noisy background, so that the textures vary along a few known directions.
std::vector<LabelledImage> synthetic_images(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<LabelledImage> items;
  const auto shapes = synthetic_training_shapes(n, seed);
  for (int k = 0; k < n; ++k) {
    LabelledImage item;
    item.name = "synthetic" + std::to_string(k);
    item.shape = shapes[k];
    item.image = cv::Mat(320, 420, CV_8U, cv::Scalar(150 + 60 * u(rng)));
    cv::Mat noise(item.image.size(), CV_8U);
    cv::randu(noise, 0, 20);
    item.image += noise;
    auto poly = [&](int first, int last, double level) {
      std::vector<cv::Point> points;
      for (int i = first; i < last; ++i) points.emplace_back(cvRound(item.shape(i, 0)), cvRound(item.shape(i, 1)));
      cv::fillConvexPoly(item.image, points, cv::Scalar(level));
    };
    poly(36, 42, 40 + 60 * u(rng));
    poly(42, 48, 40 + 60 * u(rng));
    poly(48, 60, 70 + 80 * u(rng));
    items.push_back(std::move(item));
  }
  return items;
}

}  // namespace

TEST_CASE("the texture frame holds the eye and lip regions") {
  const ShapeModel shapes = synthetic_shape_model(100, 11);
  const TextureModel frame = make_texture_frame(shapes);
  CHECK(frame.num_pixels() > 100);
  CHECK(frame.num_pixels() < static_cast<int>(frame.warp().pixels().size()) / 2);
  // The nose tip (point 30) is outside the mask, an eye corner is inside or next to it.
  const cv::Mat mask = frame.mask_image();
  const auto& ref = frame.warp().reference();
  CHECK(mask.at<std::uint8_t>(cvRound(ref(30, 1)), cvRound(ref(30, 0))) == 0);
  CHECK(mask.at<std::uint8_t>(cvRound(ref(51, 1)), cvRound(ref(51, 0))) == 255);
}

TEST_CASE("the face region holds every frame pixel of the eyes and lips, and the nose and brows too") {
  const ShapeModel shapes = synthetic_shape_model(100, 11);
  TextureModelTrainingOptions options;
  const cv::Mat eyes_lips = make_texture_frame(shapes, options).mask_image();
  options.region = TextureRegion::Face;
  const TextureModel face = make_texture_frame(shapes, options);
  const cv::Mat mask = face.mask_image();
  CHECK(cv::countNonZero(eyes_lips & ~mask) == 0);
  // Grown past the jaw, the face's hull is clipped to the frame's triangulated pixels: all of them.
  CHECK(face.num_pixels() == static_cast<int>(face.warp().pixels().size()));
  const auto& ref = face.warp().reference();
  // The nose tip, and halfway between each brow and its eye (the brows themselves are on the
  // hull's edge).
  for (const Eigen::RowVector2d& p :
       {Eigen::RowVector2d(ref.row(30)), Eigen::RowVector2d((ref.row(19) + ref.row(37)) / 2),
        Eigen::RowVector2d((ref.row(24) + ref.row(44)) / 2)})
    CHECK(mask.at<std::uint8_t>(cvRound(p.y()), cvRound(p.x())) == 255);
}

TEST_CASE("texture normalisation gives zero mean and unit variance") {
  Eigen::VectorXf t(4);
  t << 1, 2, 3, 6;
  normalise_texture(t);
  CHECK(t.mean() == Approx(0.0).margin(1e-6));
  CHECK(t.squaredNorm() / 4 == Approx(1.0));
  Eigen::VectorXf flat = Eigen::VectorXf::Constant(3, 5.0f);
  normalise_texture(flat);
  CHECK(flat.isZero());
}

TEST_CASE("texture instance and projection round trip, and the model file round trip") {
  const auto images = synthetic_images(60, 12);
  std::vector<Shape2D> shapes;
  for (const auto& i : images) shapes.push_back(i.shape);
  const ShapeModel shape_model = train_shape_model(shapes);
  TextureModelTrainingOptions options;
  options.variance_fraction = 0.98;
  const TextureModel model = train_texture_model(images, shape_model, options);
  REQUIRE(model.num_modes() > 0);
  const Eigen::MatrixXf gram = model.basis().transpose() * model.basis();
  CHECK((gram - Eigen::MatrixXf::Identity(model.num_modes(), model.num_modes())).cwiseAbs().maxCoeff() < 1e-4);

  // Parameters -> texture -> parameters.
  Eigen::VectorXf c = Eigen::VectorXf::Zero(model.num_modes());
  c(0) = 2.0f * std::sqrt(model.eigenvalues()(0));
  const Eigen::VectorXf back = model.project(model.instance(c));
  CHECK((back - c).cwiseAbs().maxCoeff() < 1e-3);

  // A training texture is explained to within the variance not kept.
  const Eigen::VectorXf t = model.sample(images[3].image, images[3].shape);
  const Eigen::VectorXf r = model.instance(model.project(t));
  CHECK((t - r).squaredNorm() / (t - model.mean()).squaredNorm() < 0.25);

  TempDir dir;
  ModelFile file;
  model.write(file);
  file.save(dir / "t.ftm");
  const TextureModel loaded = TextureModel::read(ModelFile::load(dir / "t.ftm"));
  CHECK(loaded.mean() == model.mean());
  CHECK(loaded.basis() == model.basis());
  CHECK(loaded.mask_pixels() == model.mask_pixels());
  CHECK(loaded.warp().triangles() == model.warp().triangles());
  CHECK(loaded.warp().pixels().size() == model.warp().pixels().size());
  CHECK(loaded.sample(images[5].image, images[5].shape) == model.sample(images[5].image, images[5].shape));
}

TEST_CASE("a texture model trained on real faces explains held-out faces", "[shared]") {
  FACETRACK_REQUIRE_SHARED(root, "data/300w-train-fit.txt");
  DatasetOptions fit_options{root.parent_path() / "300w-train", root};
  const auto fit = load_dataset(fit_options).items;
  std::vector<LabelledImage> subset(fit.begin(), fit.begin() + 300);
  std::vector<Shape2D> shapes;
  for (const auto& i : fit) shapes.push_back(i.shape);
  const ShapeModel shape_model = train_shape_model(shapes);
  const TextureModel model = train_texture_model(subset, shape_model);
  DatasetOptions dev_options{root.parent_path() / "300w-train", root.parent_path() / "300w-train-dev.txt"};
  const auto dev = load_dataset(dev_options).items;
  double explained = 0.0;
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXf t = model.sample(dev[k].image, dev[k].shape);
    const Eigen::VectorXf r = model.instance(model.project(t));
    explained += 1.0 - (t - r).squaredNorm() / (t - model.mean()).squaredNorm();
  }
  INFO("modes " << model.num_modes() << ", held-out variance explained " << explained / 20);
  CHECK(explained / 20 > 0.5);
}

// Found by fuzz_face_model: a TEXR whose reference shape has a coordinate of -7.8e232 reached
// the warp, whose conversion of it to int is undefined behaviour.
TEST_CASE("a texture section whose reference shape is far outside its frame is refused as corrupt") {
  ByteWriter payload;
  payload.i32(10);  // frame width and height
  payload.i32(10);
  Eigen::MatrixXd reference(3, 2);
  reference << 1, 1, 8, 1, -7.8e232, 8;
  payload.matrix_f64(reference);
  payload.vector_i32({0, 1, 2});
  payload.vector_i32({});
  payload.matrix_f32(Eigen::MatrixXf(0, 1));
  payload.matrix_f32(Eigen::MatrixXf(0, 0));
  payload.matrix_f32(Eigen::MatrixXf(0, 1));
  payload.f64(0.9);
  payload.i32(1);
  ModelFile file;
  file.add(TextureModel::kSectionTag, TextureModel::kSectionVersion, payload);
  CHECK_THROWS_WITH(TextureModel::read(file), Catch::Contains("section TEXR: corrupt (reference shape far outside"));
}
