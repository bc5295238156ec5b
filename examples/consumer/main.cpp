// Links the installed libfacetrack: builds a shape model from a few shapes, writes it, reads it
// back, and recovers a shape it generates. Prints "consumer ok" on success.

#include <facetrack/core/geometry.hpp>
#include <facetrack/core/model_file.hpp>
#include <facetrack/models/shape_model_training.hpp>

#include <cstdio>
#include <filesystem>
#include <random>

int main() {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  facetrack::Shape2D base(68, 2);
  for (int i = 0; i < 68; ++i) base.row(i) << 30 * std::cos(i * 0.37), 40 * std::sin(i * 0.37);
  std::vector<facetrack::Shape2D> shapes;
  for (int k = 0; k < 50; ++k)
    shapes.push_back(base + facetrack::Shape2D::NullaryExpr(68, 2, [&] { return noise(rng); }));

  facetrack::ShapeModelTrainingOptions options;
  options.mirroring.enabled = false;  // these are not iBUG faces
  const facetrack::ShapeModel model = facetrack::train_shape_model(shapes, options);

  const auto path = std::filesystem::temp_directory_path() / "facetrack-consumer.ftm";
  facetrack::ModelFile file;
  model.write(file);
  file.save(path);
  const facetrack::ShapeModel loaded = facetrack::ShapeModel::read(facetrack::ModelFile::load(path));
  std::filesystem::remove(path);

  const auto pose = facetrack::SimilarityTransform::from_scale_rotation(2.0, 0.1, 5.0, 6.0);
  const facetrack::Shape2D shape = loaded.instance(Eigen::VectorXd::Ones(3), pose);
  const double error = facetrack::mean_point_error(loaded.instance(loaded.project(shape).params, pose), shape);
  std::printf("consumer: %d modes, round-trip error %.2e\n", loaded.num_modes(), error);
  if (error > 1e-6) return 1;
  std::printf("consumer ok\n");
  return 0;
}
