#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "facetrack/core/error.hpp"
#include "facetrack/core/evaluation.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/models/shape_model_training.hpp"
#include "facetrack/track/landmark_refiner.hpp"
#include "facetrack/track/landmark_refiner_training.hpp"
#include "model_fixtures.hpp"
#include "synthetic_faces.hpp"
#include "test_data.hpp"

using namespace facetrack;
using namespace facetrack::testing;

namespace {

// Two points, one level of one tree of depth 1 reading the pixels under the two points: the
// left leaf (first pixel brighter by more than 10) moves both points right by a tenth of the
// box, the right leaf moves them down.
LandmarkRefiner two_point_refiner() {
  Shape2D reference(2, 2);
  reference << 10.0, 20.0, 30.0, 20.0;
  Eigen::VectorXf mean(4);
  mean << 0.25f, 0.5f, 0.75f, 0.5f;  // the reference in the box (origin 5, 5; side 40)
  RefinerLevel level;
  level.anchor = {0, 1};
  level.offset = Eigen::Matrix2Xf::Zero(2, 2);
  level.split_first = {0};
  level.split_second = {1};
  level.split_threshold = {10.0f};
  level.leaves.resize(4, 2);
  level.leaves.col(0) << 0.1f, 0.0f, 0.1f, 0.0f;
  level.leaves.col(1) << 0.0f, 0.1f, 0.0f, 0.1f;
  return LandmarkRefiner(48, reference, Eigen::Vector2d(5.0, 5.0), 40.0, mean, 1, {level});
}

struct Scene {
  ShapeModel model;
  std::vector<LabelledImage> images;
};

Scene make_scene(int n, unsigned seed) {
  Scene scene;
  // The blob faces' background noise comes from OpenCV's thread-local generator: seeded here so
  // that a scene is the same whichever tests ran before it.
  cv::theRNG() = cv::RNG(seed);
  scene.model = synthetic_shape_model(200, 31);
  scene.images = synthetic_blob_faces(scene.model, n, seed);
  return scene;
}

LandmarkRefinerTrainingOptions small_options() {
  LandmarkRefinerTrainingOptions options;
  options.crop_size = 64;
  options.box_side = 48;
  options.mirroring.enabled = false;  // the blob faces are not symmetric in their labels
  options.levels = 4;
  options.trees_per_level = 20;
  options.tree_depth = 3;
  options.feature_pool_size = 100;
  return options;
}

// A fit of a face that is off by a known error: the truth's points moved by a smooth warp.
Shape2D misfitted(const Shape2D& truth, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const double iod = 0.1 * (truth.colwise().maxCoeff() - truth.colwise().minCoeff()).maxCoeff();
  Shape2D out = truth;
  const double dx = 0.5 * iod * n(rng), dy = 0.5 * iod * n(rng), stretch = 0.06 * n(rng);
  const Eigen::RowVector2d c = centroid(truth);
  for (Eigen::Index i = 0; i < out.rows(); ++i) {
    out(i, 0) += dx + stretch * (truth(i, 0) - c.x()) + 0.2 * iod * n(rng);
    out(i, 1) += dy - stretch * (truth(i, 1) - c.y()) + 0.2 * iod * n(rng);
  }
  return out;
}

// Training faces with misfitted shapes as their fits, `fits` each.
std::vector<RefinerTrainingFace> misfitted_faces(const std::vector<LabelledImage>& images, int fits, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<RefinerTrainingFace> faces;
  for (const auto& image : images) {
    RefinerTrainingFace face{image.image, image.shape, {}};
    for (int k = 0; k < fits; ++k) face.fits.push_back(misfitted(image.shape, rng));
    faces.push_back(std::move(face));
  }
  return faces;
}

double mean_error(const std::vector<Shape2D>& estimates, const std::vector<LabelledImage>& images) {
  double sum = 0.0;
  for (std::size_t i = 0; i < images.size(); ++i) sum += mean_point_error(estimates[i], images[i].shape);
  return sum / static_cast<double>(images.size());
}

}  // namespace

TEST_CASE("landmark refiner: a hand-made tree sends the shape to the leaf its pixels choose") {
  const LandmarkRefiner refiner = two_point_refiner();
  REQUIRE(refiner.num_trees() == 1);
  Shape2D start(2, 2);
  start << 15.0, 25.0, 35.0, 25.0;  // the mean in crop pixels: 5 + 40 * (0.25, 0.5), ...
  cv::Mat crop(48, 48, CV_8U, cv::Scalar(100));
  crop.at<std::uint8_t>(25, 15) = 200;  // first point brighter: left leaf, both move right by 4 px
  Shape2D out = refiner.refine_in_crop(crop, start);
  CHECK(out(0, 0) == Approx(19.0));
  CHECK(out(1, 1) == Approx(25.0));
  crop.at<std::uint8_t>(25, 15) = 100;  // equal: right leaf, both move down
  out = refiner.refine_in_crop(crop, start);
  CHECK(out(0, 0) == Approx(15.0));
  CHECK(out(1, 1) == Approx(29.0));
  // An empty refiner returns the fit.
  CHECK(LandmarkRefiner().refine(crop, start) == start);
}

TEST_CASE("landmark refiner: the crop follows the fit's similarity, so a moved image gives the moved result") {
  const LandmarkRefiner refiner = two_point_refiner();
  cv::Mat image(200, 300, CV_8U, cv::Scalar(100));
  // The fit at twice the reference's scale, moved to (100, 50): point 0 sits at (120, 90).
  Shape2D fitted = refiner.reference() * 2.0;
  fitted.col(0).array() += 100.0;
  fitted.col(1).array() += 50.0;
  cv::circle(image, cv::Point(120, 90), 3, cv::Scalar(220), -1);
  const Shape2D out = refiner.refine(image, fitted);
  // Left leaf: 0.1 of the box (40 crop px) = 4 crop px = 8 image px to the right.
  CHECK(out(0, 0) == Approx(fitted(0, 0) + 8.0).margin(1e-6));
  CHECK(out(0, 1) == Approx(fitted(0, 1)).margin(1e-6));
}

TEST_CASE("landmark refiner: parts that do not fit together are refused") {
  const LandmarkRefiner good = two_point_refiner();
  std::vector<RefinerLevel> levels = good.levels();
  levels[0].split_first = {5};  // a feature pixel the level does not have
  CHECK_THROWS_AS(LandmarkRefiner(48, good.reference(), {5, 5}, 40, Eigen::VectorXf::Zero(4), 1, levels), Error);
  levels = good.levels();
  levels[0].leaves = Eigen::MatrixXf::Zero(4, 3);  // not 2 leaves per tree
  CHECK_THROWS_AS(LandmarkRefiner(48, good.reference(), {5, 5}, 40, Eigen::VectorXf::Zero(4), 1, levels), Error);
  CHECK_THROWS_AS(LandmarkRefiner(48, good.reference(), {5, 5}, 40, Eigen::VectorXf::Zero(6), 1, good.levels()), Error);
}

TEST_CASE("landmark refiner: trained on misfitted blob faces, it corrects unseen misfitted shapes") {
  const Scene train = make_scene(60, 5);
  LandmarkRefinerSummary summary;
  const LandmarkRefiner refiner =
      train_landmark_refiner(misfitted_faces(train.images, 4, 2), train.model, small_options(), &summary);
  CHECK(refiner.num_levels() == 4);
  CHECK(refiner.num_trees() == 80);
  CHECK(refiner.features_per_level() == 100);
  CHECK(summary.training_fits == 240);
  CHECK(summary.refined_nme < 0.7 * summary.fitted_nme);

  const Scene test = make_scene(30, 77);
  std::mt19937 rng(3);
  std::vector<Shape2D> before, after;
  for (const auto& image : test.images) {
    before.push_back(misfitted(image.shape, rng));
    after.push_back(refiner.refine(image.image, before.back()));
  }
  const double error_before = mean_error(before, test.images), error_after = mean_error(after, test.images);
  INFO("mean point error " << error_before << " -> " << error_after << " px");
  CHECK(error_after < 0.7 * error_before);
}

TEST_CASE("landmark refiner: round trip through a model file, corrupt and newer sections refused") {
  const Scene train = make_scene(30, 9);
  LandmarkRefinerTrainingOptions options = small_options();
  options.levels = 2;
  const auto faces = misfitted_faces(train.images, 2, 4);
  const LandmarkRefiner refiner = train_landmark_refiner(faces, train.model, options);
  // The same inputs give the same refiner.
  const LandmarkRefiner again = train_landmark_refiner(faces, train.model, options);
  CHECK(again.levels().back().leaves == refiner.levels().back().leaves);
  TempDir dir;
  ModelFile file;
  refiner.write(file);
  file.save(dir / "r.ftm");
  const LandmarkRefiner back = LandmarkRefiner::read(ModelFile::load(dir / "r.ftm"));
  REQUIRE(back.num_levels() == refiner.num_levels());
  CHECK(back.num_trees() == refiner.num_trees());
  CHECK(back.tree_depth() == refiner.tree_depth());
  CHECK(back.mean_shape() == refiner.mean_shape());
  CHECK(back.reference() == refiner.reference());
  for (int l = 0; l < back.num_levels(); ++l) {
    CHECK(back.levels()[l].anchor == refiner.levels()[l].anchor);
    CHECK(back.levels()[l].offset == refiner.levels()[l].offset);
    CHECK(back.levels()[l].split_threshold == refiner.levels()[l].split_threshold);
    CHECK(back.levels()[l].leaves == refiner.levels()[l].leaves);
  }
  const LabelledImage& face = train.images.front();
  std::mt19937 rng(1);
  const Shape2D start = misfitted(face.shape, rng);
  CHECK(back.refine(face.image, start) == refiner.refine(face.image, start));

  // A newer section version.
  ModelFile newer;
  ByteWriter payload;
  payload.i32(64);
  newer.add(make_tag("LREF"), LandmarkRefiner::kSectionVersion + 1, payload);
  CHECK_THROWS_WITH(LandmarkRefiner::read(newer), Catch::Contains("newer"));
  // A truncated section.
  ModelFile truncated;
  ByteWriter short_payload;
  short_payload.i32(64);
  short_payload.matrix_f64(refiner.reference());
  truncated.add(make_tag("LREF"), LandmarkRefiner::kSectionVersion, short_payload);
  CHECK_THROWS_AS(LandmarkRefiner::read(truncated), Error);
  // A split that reads a pixel the level does not have: corrupt, named as such.
  std::vector<RefinerLevel> levels = refiner.levels();
  ModelFile bad;
  ByteWriter bad_payload;
  bad_payload.i32(refiner.crop_size());
  bad_payload.matrix_f64(refiner.reference());
  bad_payload.f64(8.0);
  bad_payload.f64(8.0);
  bad_payload.f64(48.0);
  bad_payload.matrix_f32(Eigen::VectorXf::Zero(2 * refiner.num_points()));
  bad_payload.i32(refiner.tree_depth());
  bad_payload.u32(1);
  levels[0].split_first[0] = 100000;
  bad_payload.vector_i32(levels[0].anchor);
  bad_payload.matrix_f32(levels[0].offset);
  bad_payload.vector_i32(levels[0].split_first);
  bad_payload.vector_i32(levels[0].split_second);
  bad_payload.matrix_f32(Eigen::Map<const Eigen::VectorXf>(levels[0].split_threshold.data(),
                                                           static_cast<long>(levels[0].split_threshold.size())));
  bad_payload.matrix_f32(levels[0].leaves);
  bad.add(make_tag("LREF"), LandmarkRefiner::kSectionVersion, bad_payload);
  CHECK_THROWS_WITH(LandmarkRefiner::read(bad), Catch::Contains("corrupt"));
}

TEST_CASE("landmark refiner training: the crops, too few faces and bad options refused") {
  const Scene scene = make_scene(25, 4);
  LandmarkRefinerTrainingOptions options = small_options();
  const Shape2D reference = refiner_reference(scene.model, options.crop_size, options.box_side);
  const double side = (reference.colwise().maxCoeff() - reference.colwise().minCoeff()).maxCoeff();
  CHECK(side == Approx(options.box_side));
  // Without degradation the training crop is the plain crop of the fit.
  RefinerAugmentationOptions& a = options.augmentation;
  a.photometric_probability = a.blur_probability = a.noise_probability = a.jpeg_probability = 0;
  a.occluder_probability = 0;
  const LabelledImage& face = scene.images[0];
  const SimilarityTransform to_image = align_similarity(reference, face.shape);
  const cv::Mat crop = refiner_training_crop(face.image, to_image, to_image.inverse().apply(face.shape), options, 1);
  CHECK(cv::norm(crop, warp_refiner_crop(face.image, to_image, options.crop_size), cv::NORM_INF) == 0.0);
  // With every degradation it differs, and the same seed gives the same crop.
  a.photometric_probability = a.blur_probability = a.noise_probability = a.jpeg_probability = 1;
  a.occluder_probability = 1;
  const cv::Mat degraded =
      refiner_training_crop(face.image, to_image, to_image.inverse().apply(face.shape), options, 1);
  CHECK(cv::norm(degraded, crop, cv::NORM_L1) > 0.0);
  CHECK(cv::norm(degraded,
                 refiner_training_crop(face.image, to_image, to_image.inverse().apply(face.shape), options, 1),
                 cv::NORM_INF) == 0.0);

  std::vector<LabelledImage> few(scene.images.begin(), scene.images.begin() + 5);
  CHECK_THROWS_AS(train_landmark_refiner(misfitted_faces(few, 2, 1), scene.model, small_options()), Error);
  LandmarkRefinerTrainingOptions bad = small_options();
  bad.box_side = 100;  // larger than the crop
  CHECK_THROWS_AS(bad.validate(), Error);
  bad = small_options();
  bad.augmentation.jpeg_probability = 1.5;
  CHECK_THROWS_AS(bad.validate(), Error);
  bad = small_options();
  bad.tree_depth = 9;
  CHECK_THROWS_AS(bad.validate(), Error);
  bad = small_options();
  bad.cross_fit_folds = 0;
  CHECK_THROWS_AS(bad.validate(), Error);
  bad = small_options();
  bad.copies_per_fit = 0;
  CHECK_THROWS_AS(bad.validate(), Error);
  // Moved copies of each fit are further samples.
  LandmarkRefinerTrainingOptions copies = small_options();
  copies.copies_per_fit = 2;
  copies.levels = 1;
  copies.trees_per_level = 2;
  LandmarkRefinerSummary summary;
  train_landmark_refiner(misfitted_faces(scene.images, 1, 1), scene.model, copies, &summary);
  CHECK(summary.training_fits == 50);
  CHECK_NOTHROW(LandmarkRefinerTrainingOptions{}.validate());
}

TEST_CASE("landmark refiner training: the folds of cross-fitting keep the faces of one photo together") {
  CHECK(photo_key("afw_111076519_2") == "afw_111076519");
  CHECK(photo_key("helen_trainset_2195220502_1") == "helen_trainset_2195220502");
  CHECK(photo_key("lfpw_trainset_image_0001") == "lfpw_trainset_image_0001");  // the number is the photo's
  CHECK(photo_key("face") == "face");
  CHECK(photo_key("face_") == "face_");
  CHECK(photo_key("face_x1") == "face_x1");
  std::vector<LabelledImage> items(6);
  const char* names[] = {"a_1", "a_2", "b_1", "c_1", "c_2", "d"};
  for (int i = 0; i < 6; ++i) items[i].name = names[i];
  CHECK(cross_fit_fold_of(items, 2) == std::vector<int>{0, 0, 1, 0, 0, 1});
  CHECK(cross_fit_fold_of(items, 3) == std::vector<int>{0, 0, 1, 2, 2, 0});
  CHECK(cross_fit_fold_of(items, 1) == std::vector<int>(6, 0));
}
