#include <catch2/catch.hpp>

#include "facetrack/core/dataset.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/models/shape_model_training.hpp"
#include "model_fixtures.hpp"
#include "test_data.hpp"

using namespace facetrack;
using namespace facetrack::testing;

TEST_CASE("a shape made from known parameters and pose is recovered exactly") {
  const ShapeModel model = synthetic_shape_model(300, 1);
  REQUIRE(model.num_modes() >= 3);
  Eigen::VectorXd truth = Eigen::VectorXd::Zero(model.num_modes());
  for (int i = 0; i < model.num_modes(); ++i) truth(i) = (i % 2 ? -1.5 : 2.0) * std::sqrt(model.eigenvalues()(i));
  const auto pose = SimilarityTransform::from_scale_rotation(87.0, 0.4, 320.0, 241.0);
  const Shape2D shape = model.instance(truth, pose);

  const ShapeParameters found = model.project(shape);
  CHECK((found.params - truth).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(found.pose.scale() == Approx(87.0).epsilon(1e-10));
  CHECK(found.pose.rotation() == Approx(0.4).epsilon(1e-10));
  CHECK(found.pose.tx == Approx(320.0).epsilon(1e-10));
  CHECK(found.pose.ty == Approx(241.0).epsilon(1e-10));
  CHECK(mean_point_error(model.instance(found.params, found.pose), shape) < 1e-8);
}

TEST_CASE("the basis is orthonormal and orthogonal to the mean's similarity motions") {
  const ShapeModel model = synthetic_shape_model(200, 2);
  const Eigen::MatrixXd gram = model.basis().transpose() * model.basis();
  CHECK((gram - Eigen::MatrixXd::Identity(model.num_modes(), model.num_modes())).cwiseAbs().maxCoeff() < 1e-10);
  CHECK((similarity_basis(model.mean()).transpose() * model.basis()).cwiseAbs().maxCoeff() < 1e-10);
  // Eigenvalues descending.
  for (int i = 1; i < model.num_modes(); ++i) CHECK(model.eigenvalues()(i) <= model.eigenvalues()(i - 1));
  // The mean is normalised: centred, unit RMS radius.
  const Shape2D mean = model.mean_shape();
  CHECK(centroid(mean).norm() < 1e-12);
  CHECK(std::sqrt(mean.squaredNorm() / 68.0) == Approx(1.0));
}

TEST_CASE("alignment is invariant to a similarity transform of the input") {
  const auto shapes = synthetic_training_shapes(150, 3);
  std::vector<Shape2D> moved;
  const auto t = SimilarityTransform::from_scale_rotation(3.3, -1.2, -500.0, 77.0);
  for (const auto& s : shapes) moved.push_back(t.apply(s));
  Shape2D mean_a, mean_b;
  const auto aligned_a = procrustes_align(shapes, mean_a);
  const auto aligned_b = procrustes_align(moved, mean_b);
  // The two means differ at most by a rotation (the Procrustes frame is fixed by the first
  // shape); after removing it, every aligned shape agrees.
  const auto r = align_similarity(mean_b, mean_a);
  CHECK(r.scale() == Approx(1.0));
  for (std::size_t i = 0; i < shapes.size(); ++i) CHECK(mean_point_error(r.apply(aligned_b[i]), aligned_a[i]) < 1e-9);

  const ShapeModel ma = train_shape_model(shapes), mb = train_shape_model(moved);
  REQUIRE(ma.num_modes() == mb.num_modes());
  CHECK((ma.eigenvalues() - mb.eigenvalues()).cwiseAbs().maxCoeff() < 1e-10);
}

TEST_CASE("mirrored training makes the model symmetric") {
  const ShapeModel model = synthetic_shape_model(100, 4);
  const Shape2D mean = model.mean_shape();
  const Shape2D mirrored = mirror_shape(mean, 0);
  const auto t = align_similarity(mirrored, mean);
  CHECK(mean_point_error(t.apply(mirrored), mean) < 1e-6);
}

TEST_CASE("clamping limits each parameter to +-3 sd") {
  const ShapeModel model = synthetic_shape_model(100, 5);
  const Eigen::VectorXd big = Eigen::VectorXd::Constant(model.num_modes(), 1e6);
  const Eigen::VectorXd c = model.clamp(big);
  for (int i = 0; i < c.size(); ++i) CHECK(c(i) == Approx(3.0 * std::sqrt(model.eigenvalues()(i))));
  CHECK(model.clamp(-big)(0) == Approx(-3.0 * std::sqrt(model.eigenvalues()(0))));
}

TEST_CASE("training options are validated") {
  ShapeModelTrainingOptions options;
  options.variance_fraction = 1.5;
  CHECK_THROWS_AS(train_shape_model(synthetic_training_shapes(10, 6), options), Error);
  CHECK_THROWS_AS(train_shape_model({Shape2D::Zero(68, 2)}), Error);
}

TEST_CASE("shape model file round trip") {
  TempDir dir;
  const ShapeModel model = synthetic_shape_model(100, 7);
  ModelFile file;
  model.write(file);
  file.save(dir / "s.ftm");
  const ShapeModel back = ShapeModel::read(ModelFile::load(dir / "s.ftm"));
  CHECK(back.mean() == model.mean());
  CHECK(back.basis() == model.basis());
  CHECK(back.eigenvalues() == model.eigenvalues());
  CHECK(back.variance_fraction() == model.variance_fraction());
  CHECK(back.training_shapes() == model.training_shapes());
  CHECK_THROWS_WITH(ShapeModel::read(ModelFile()), Catch::Contains("no SHAP section"));
}

TEST_CASE("on the dev split, a model trained on the fit split reconstructs held-out shapes", "[shared]") {
  FACETRACK_REQUIRE_SHARED(root, "data/300w-train-fit.txt");
  auto load = [&](const char* list) {
    DatasetOptions options{root.parent_path() / "300w-train", root.parent_path() / list};
    options.load_images = false;
    std::vector<Shape2D> shapes;
    for (const auto& item : load_dataset(options).items) shapes.push_back(item.shape);
    return shapes;
  };
  const auto fit = load("300w-train-fit.txt");
  const auto dev = load("300w-train-dev.txt");
  const ShapeModel model = train_shape_model(fit);
  double total = 0.0;
  for (const auto& s : dev) {
    const ShapeParameters p = model.project(s);
    total += mean_point_error(model.instance(model.clamp(p.params), p.pose), s) / ibug68::inter_ocular_distance(s);
  }
  const double mean_error = total / static_cast<double>(dev.size());
  INFO("modes " << model.num_modes() << ", mean reconstruction error " << 100 * mean_error << "% of IOD");
  // The default keeps 99% of the variance: 45 modes, 0.88% (docs/results.md, "Shape model").
  CHECK(model.num_modes() >= 30);
  CHECK(model.num_modes() <= 50);
  CHECK(mean_error < 0.01);
}
