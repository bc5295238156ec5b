#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <random>

#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/track/face_model_training.hpp"
#include "model_fixtures.hpp"
#include "synthetic_faces.hpp"
#include "test_data.hpp"
#include "track_fixtures.hpp"

using namespace facetrack;
using namespace facetrack::testing;

namespace {

constexpr double kRadians = 3.14159265358979323846 / 180.0;

const Points3D& mean_head() {
  static const Points3D head = mean_head_from(synthetic_face(0, 0));
  return head;
}

// Blob faces of the mean head turned by up to 40 degrees either way (so that some are profile
// faces), in 240 x 240 images, with their labels.
Dataset turned_blob_faces(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Dataset dataset;
  for (int k = 0; k < n; ++k) {
    WeakPerspectivePose pose;
    pose.rotation = {8 * kRadians * u(rng), 40 * kRadians * u(rng), 6 * kRadians * u(rng)};
    pose.scale = 1.5 + 0.1 * u(rng);
    pose.translation = {120 + 6 * u(rng), 125 + 6 * u(rng)};
    LabelledImage item;
    item.name = "blob" + std::to_string(k);
    item.shape = pose.project(mean_head());
    item.image = render_blob_face(item.shape, cv::Size(240, 240), rng);
    dataset.items.push_back(std::move(item));
  }
  return dataset;
}

// Small and quick stages; mirrors left out (they only double the work here).
FaceModelTrainingOptions quick_options() {
  FaceModelTrainingOptions options;
  options.mirroring.enabled = false;
  options.measure_label_x_offset = false;  // blob faces have no labelling convention to measure
  options.patches.scales = {25.0, 40.0};
  options.profile_views.min_faces = 5;
  options.texture_regressor.starts_per_face = 1;
  options.texture_regressor.occluded_starts_per_face = 0;  // tested in test_texture_term.cpp
  options.texture_regressor.fit.windows = {15, 9};
  options.texture_regressor.texture.frame_inter_ocular = 12.0;
  options.fine_texture_regressor.starts_per_face = 1;
  options.fine_texture_regressor.occluded_starts_per_face = 0;
  options.fine_texture_regressor.fit.windows = {15, 9};
  options.fine_texture_regressor.texture.frame_inter_ocular = 20.0;
  // Its fits start from the detector, which finds no blob faces: trained on photos in
  // tests/apps/test_ft_train.cpp, its parts tested in tests/fit/test_response_map_regressor.cpp.
  options.train_response_map_regressor = false;
  return options;
}

// What training needs besides the images, in files: the mean head, and a model to take the
// detector-box initialiser from (the face detector finds no blob faces). The source's start
// regressor (all zero weights) predicts the parameters of the shape model that `options` trains
// from `dataset`, so it is copied.
struct Sources {
  TempDir dir;
  std::filesystem::path mean_head, initialiser;
};

const Sources& sources(const Dataset& dataset, const FaceModelTrainingOptions& options) {
  static Sources s;
  if (!s.initialiser.empty()) return s;
  s.mean_head = s.dir / "mean_head.txt";
  write_landmarks_3d(s.mean_head, mean_head());
  FaceModel source;
  std::vector<Shape2D> shapes;
  for (const auto& item : dataset.items) shapes.push_back(item.shape);
  ShapeModelTrainingOptions shape_options = options.shape;
  shape_options.mirroring = options.mirroring;
  source.shape = train_shape_model(shapes, shape_options);
  PatchTrainingOptions patch_options;
  patch_options.scales = {25.0};
  patch_options.patch_size = 5;
  source.patches =
      train_patch_experts({dataset.items.begin(), dataset.items.begin() + 10}, source.shape, patch_options);
  BoxPlacement frontal;
  frontal.scale_per_width = 0.4;
  frontal.samples = 30;
  source.initialiser = FaceInitialiser(frontal, {}, 0.9);
  StartRegressorStage stage;
  stage.crop_size = 32;
  stage.model_to_crop = SimilarityTransform::from_scale_rotation(10.0, 0.0, 0.0, 0.0);
  const int features = StartRegressor::feature_size(stage.kind, stage.crop_size, 68);
  stage.weights = Eigen::MatrixXf::Zero(features + 1, 4 + 2);
  source.start_regressor = StartRegressor(68, 2, {stage});
  s.initialiser = s.dir / "source.ftm";
  source.save(s.initialiser);
  return s;
}

struct Trained {
  Dataset dataset;
  FaceModelTrainingOptions options;
  FaceModelTraining training;
};

// One training run of every stage but the detector's, shared by the tests below.
const Trained& trained() {
  static const Trained t = [] {
    Trained out;
    out.dataset = turned_blob_faces(30, 5);
    out.options = quick_options();
    const Sources& files = sources(out.dataset, out.options);
    out.options.mean_head = files.mean_head;
    out.options.initialiser_from = files.initialiser;
    out.training = train_face_model(out.dataset, out.options);
    return out;
  }();
  return t;
}

std::vector<std::uint8_t> saved_bytes(const FaceModel& model, const TempDir& dir, const std::string& name) {
  model.save(dir / name);
  std::ifstream in(dir / name, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

TEST_CASE("face model training: every stage, in order, from blob faces and the files it is given") {
  const Trained& t = trained();
  const FaceModel& model = t.training.model;
  const FaceModelTrainingSummary& summary = t.training.summary;
  CHECK(model.shape.num_points() == 68);
  CHECK(model.shape.training_shapes() == 30);  // without mirrors
  CHECK(model.texture.num_modes() > 0);
  CHECK(model.patches.num_scales() == 2);
  CHECK(model.patches.num_channels() == 2);
  // The still-image experts: the same landmarks, scales and patches, with the orientation
  // channels; the still-image fit takes them.
  REQUIRE_FALSE(model.still_patches.empty());
  CHECK(model.still_patches.num_channels() == 6);
  CHECK(model.still_patches.num_scales() == 2);
  CHECK(model.still_patches.patch_size() == model.patches.patch_size());
  CHECK(&model.still_image_patches() == &model.still_patches);
  // Profile views on the faces turned beyond 25 degrees (about 3 in 8 of them).
  CHECK(summary.profile_faces >= 5);
  REQUIRE_FALSE(model.profiles.empty());
  CHECK(model.profiles.positive_yaw.num_scales() == 2);
  // The texture regressor from the CLM's fits with these patch experts.
  CHECK(summary.texture_regressor.training_fits == 30);
  CHECK_FALSE(model.texture_regressor.empty());
  // The fine texture regressor from the fits that end in that regressor's step, in its own frame.
  CHECK(summary.fine_texture_regressor.training_fits == 30);
  REQUIRE_FALSE(model.fine_texture_regressor.empty());
  CHECK(model.fine_texture_regressor.num_pixels() > model.texture_regressor.num_pixels());
  // The initialiser and the start regressor of the source (same shape model).
  const FaceModel source = FaceModel::load(t.options.initialiser_from);
  CHECK(model.initialiser.frontal().scale_per_width == source.initialiser.frontal().scale_per_width);
  CHECK(model.start_regressor.num_stages() == 1);
  // The mean head, as read from its file.
  CHECK(model.head_pose.mean_head().isApprox(mean_head(), 1e-14));
  CHECK(summary.mean_head_source == t.options.mean_head);
  CHECK(summary.warnings.empty());
  // The model file keeps all of it, HEAD included.
  TempDir dir;
  model.save(dir / "m.ftm");
  const FaceModel back = FaceModel::load(dir / "m.ftm");
  CHECK(back.head_pose.mean_head() == model.head_pose.mean_head());
  CHECK_FALSE(back.profiles.empty());
  REQUIRE(back.still_patches.num_channels() == 6);
  REQUIRE(back.still_patches.hidden_units() == 8);
  CHECK(cv::norm(back.still_patches.scale(1).experts[30].neurons[7].weights[5],
                 model.still_patches.scale(1).experts[30].neurons[7].weights[5], cv::NORM_INF) == 0.0);
}

TEST_CASE("face model: sections TXF2 and TXR2, the fine texture regressor, round-trip; bad ones are refused") {
  const FaceModel& model = trained().training.model;
  REQUIRE_FALSE(model.fine_texture_regressor.empty());
  TempDir dir;
  model.save(dir / "m.ftm");
  const FaceModel back = FaceModel::load(dir / "m.ftm");
  CHECK(back.fine_texture_regressor.weights() == model.fine_texture_regressor.weights());
  CHECK(back.fine_texture_regressor.residual_variance() == model.fine_texture_regressor.residual_variance());
  CHECK(back.fine_texture_regressor.texture().mean() == model.fine_texture_regressor.texture().mean());
  CHECK(back.texture_regressor.weights() == model.texture_regressor.weights());
  // The same layout as TXRG and TXRF (docs/model-format.md), under the model's own tags.
  ModelFile file = ModelFile::load(dir / "m.ftm");
  CHECK(file.section(make_tag("TXR2")).version == TextureRegressor::kSectionVersion);
  CHECK(file.has(make_tag("TXF2")));
  const auto with_section = [&](const SectionTag& tag, std::uint32_t version, const ByteWriter& payload,
                                const char* name) {
    ModelFile changed = file;
    changed.add(tag, version, payload);
    changed.save(dir / name);
    return dir / name;
  };
  ByteWriter truncated;
  truncated.i32(3);
  CHECK_THROWS_WITH(FaceModel::load(with_section(make_tag("TXR2"), 2, truncated, "short.ftm")),
                    Catch::Contains("short.ftm, section TXR2"));
  const std::uint32_t newer = TextureRegressor::kSectionVersion + 1;
  CHECK_THROWS_WITH(
      FaceModel::load(with_section(make_tag("TXR2"), newer, truncated, "newer.ftm")),
      Catch::Contains("section TXR2: version " + std::to_string(newer) + " was written by a newer facetrack"));
  // The first regressor's frame under the second's tag: the weights do not fit it.
  ModelFile mixed = file;
  model.texture_regressor.texture().write(mixed, make_tag("TXF2"));  // replaces the fine frame
  mixed.save(dir / "mixed.ftm");
  CHECK_THROWS_WITH(FaceModel::load(dir / "mixed.ftm"),
                    Catch::Contains("section TXR2: corrupt (the weights do not match the features of its texture "
                                    "frame TXF2)"));
}

TEST_CASE("face model: section RMRG, the response maps' regressor, round-trips; one the experts lack is refused") {
  FaceModel model = trained().training.model;
  REQUIRE(model.response_map_regressor.empty());  // not trained on blob faces (quick_options)
  const int window = 3, scale = model.still_image_patches().num_scales() - 1;
  const Eigen::MatrixXf weights = Eigen::MatrixXf::Constant(
      ResponseMapRegressor::num_features(model.shape.num_points(), window) + 1, 2 * model.shape.num_points(), 0.25f);
  model.response_map_regressor = ResponseMapRegressor(scale, window, weights, 7);
  TempDir dir;
  model.save(dir / "m.ftm");
  const FaceModel back = FaceModel::load(dir / "m.ftm");
  CHECK(back.response_map_regressor.weights() == weights);
  CHECK(back.response_map_regressor.scale() == scale);
  // A regressor of a patch scale the still-image experts do not have.
  model.response_map_regressor = ResponseMapRegressor(scale + 1, window, weights, 7);
  model.save(dir / "beyond.ftm");
  CHECK_THROWS_WITH(FaceModel::load(dir / "beyond.ftm"),
                    Catch::Contains("beyond.ftm: corrupt model (the response maps' regressor and the patch experts "
                                    "disagree)"));
}

TEST_CASE("face model: section LABL, the labels' x offset, round-trips; older files read 0; bad ones are refused") {
  FaceModel model = trained().training.model;
  CHECK(model.label_x_offset == 0.0);  // trained at the offset given, 0
  model.label_x_offset = 0.75;
  TempDir dir;
  model.save(dir / "m.ftm");
  CHECK(FaceModel::load(dir / "m.ftm").label_x_offset == 0.75);
  // Its layout (docs/model-format.md): one f64.
  ModelFile file = ModelFile::load(dir / "m.ftm");
  REQUIRE(file.section(FaceModel::kLabelOffsetTag).payload.size() == 8);
  const auto with_section = [&](std::uint32_t version, double offset, const char* name) {
    ByteWriter payload;
    payload.f64(offset);
    file.add(FaceModel::kLabelOffsetTag, version, payload);
    file.save(dir / name);
    return dir / name;
  };
  CHECK_THROWS_WITH(FaceModel::load(with_section(2, 0.5, "newer.ftm")),
                    Catch::Contains("section LABL: version 2 was written by a newer facetrack"));
  CHECK_THROWS_WITH(FaceModel::load(with_section(1, 25.0, "far.ftm")),
                    Catch::Contains("far.ftm, section LABL: corrupt (label x offset beyond 10 px)"));
  CHECK_THROWS_WITH(FaceModel::load(with_section(1, std::nan(""), "nan.ftm")), Catch::Contains("corrupt"));
  // A model written before the section: its fits are mirrored back at 0.
  ModelFile older;
  model.shape.write(older);
  model.patches.write(older);
  model.initialiser.write(older);
  older.save(dir / "older.ftm");
  CHECK(FaceModel::load(dir / "older.ftm").label_x_offset == 0.0);
}

TEST_CASE("face model training: the same data and options give the same bytes") {
  const Trained& t = trained();
  const FaceModelTraining again = train_face_model(t.dataset, t.options);
  TempDir dir;
  CHECK(saved_bytes(again.model, dir, "a.ftm") == saved_bytes(t.training.model, dir, "b.ftm"));
}

TEST_CASE("face model training: the report says what each part is and what training measured") {
  const Trained& t = trained();
  const std::string report = t.training.report();
  INFO(report);
  CHECK_THAT(report,
             Catch::StartsWith("training images: 30 used, 0 skipped\nmirrored copies: none; the labels 0.00 px right "
                               "of their content (as given)\nshape model: 68 points, "));
  CHECK_THAT(report, Catch::Contains("texture regressor: 30 training fits, on intensities + gradient histograms"));
  CHECK_THAT(report,
             Catch::Contains("\nfine texture regressor: 30 training fits, on intensities + gradient histograms"));
  CHECK_THAT(report,
             Catch::Contains("\npatch experts: 68 landmarks x 2 scales (IOD 25 40 px), 11 x 11 patches, 2 feature "
                             "channels, linear\nstill-image patch experts: 68 landmarks x 2 scales (IOD 25 40 px), "
                             "11 x 11 patches, 6 feature channels, 8 hidden units each\n"));
  CHECK_THAT(report, Catch::Contains("profile views: yaw beyond +-25 degrees, " +
                                     std::to_string(t.training.summary.profile_faces) + " faces per view"));
  CHECK_THAT(report, Catch::Contains("start regressor: 1 global and 0 local stages, 2 shape modes\n"));
  CHECK_THAT(report, Catch::Contains("(from " + t.options.initialiser_from.string() + ")"));
  CHECK_THAT(report, Catch::EndsWith("mean 3D head: 68 points, for the head pose and the profile views' yaw (from " +
                                     t.options.mean_head.string() + ")\n"));
  // From the model alone (ft-inspect): its own numbers, the same lines where they are the same.
  const std::string from_file = face_model_report(t.training.model);
  INFO(from_file);
  CHECK_THAT(from_file, Catch::StartsWith("shape model: 68 points, "));
  CHECK_THAT(from_file, Catch::Contains("profile views: one each way, 68 landmarks x 2 scales"));
  CHECK_THAT(from_file, Catch::Contains("features (intensities + gradient histograms"));
  CHECK_THAT(from_file, Catch::EndsWith("mean 3D head: 68 points, for the head pose and the profile views' yaw\n"));
  CHECK_THAT(face_model_report(FaceModel()),
             Catch::Contains("patch experts: none\n") && Catch::Contains("mean 3D head: none"));
}

TEST_CASE("face model training: a base model's parts are taken, the rest retrained") {
  const Trained& t = trained();
  TempDir dir;
  t.training.model.save(dir / "base.ftm");
  FaceModelTrainingOptions options = t.options;
  options.base_model = dir / "base.ftm";
  options.mean_head.clear();  // the base model's is kept
  options.texture_regressor.ridge = 30.0;
  const FaceModelTraining again = train_face_model(t.dataset, options);
  const FaceModel& model = again.model;
  CHECK(model.shape.mean() == t.training.model.shape.mean());
  CHECK(cv::norm(model.patches.scale(0).experts[0].weights[0], t.training.model.patches.scale(0).experts[0].weights[0],
                 cv::NORM_INF) == 0.0);
  CHECK_FALSE(model.profiles.empty());
  CHECK(model.head_pose.mean_head() == t.training.model.head_pose.mean_head());
  CHECK(again.summary.mean_head_source == options.base_model);
  CHECK(again.summary.profile_faces == -1);
  // The texture regressor is trained again (here with another ridge), the start regressor taken
  // from the initialiser's source again.
  CHECK(again.summary.texture_regressor.training_fits == 30);
  CHECK_FALSE(model.texture_regressor.weights().isApprox(t.training.model.texture_regressor.weights()));
  CHECK(model.start_regressor.num_stages() == 1);
  CHECK_THAT(again.report(), Catch::Contains("profile views: yes (from " + options.base_model.string() + ")"));
}

TEST_CASE("face model training: what is left out, and why") {
  const Trained& t = trained();
  SECTION("a start regressor of another shape model is not copied: the detector is run to train one") {
    FaceModelTrainingOptions options = t.options;
    options.shape.variance_fraction = 0.8;
    options.train_profile_views = false;
    options.train_texture_regressor = false;
    // The detector finds no blob faces, so here that run stops the training, naming the detector;
    // ft-train's test trains the start regressor afresh on real faces.
    CHECK_THROWS_WITH(train_face_model(t.dataset, options), Catch::Contains("detector"));
  }
  SECTION("no still-image experts when asked for none: still images take the tracker's") {
    FaceModelTrainingOptions options = t.options;
    options.still_patch_channels = 0;
    options.train_profile_views = false;
    options.train_texture_regressor = false;
    const FaceModelTraining plain = train_face_model(t.dataset, options);
    CHECK(plain.model.still_patches.empty());
    CHECK(&plain.model.still_image_patches() == &plain.model.patches);
    CHECK_THAT(plain.report(), Catch::Contains("still-image patch experts: none\n"));
    options.still_patch_channels = 3;
    CHECK_THROWS_WITH(train_face_model(t.dataset, options), Catch::Contains("still_patch_channels must be 0"));
  }
  SECTION("nonlinear still-image experts, also with the tracker's channels") {
    FaceModelTrainingOptions options = t.options;
    options.still_patch_channels = options.patches.channels;
    options.still_patch_hidden_units = 3;
    options.patches.neural_epochs = 3;
    options.train_profile_views = false;
    options.train_texture_regressor = false;
    const FaceModelTraining neural = train_face_model(t.dataset, options);
    CHECK(neural.model.still_patches.hidden_units() == 3);
    CHECK(neural.model.still_patches.num_channels() == neural.model.patches.num_channels());
    CHECK(neural.model.patches.hidden_units() == 0);
    CHECK_THAT(neural.report(), Catch::Contains("3 hidden units each\n"));
    options.still_patch_hidden_units = -1;
    CHECK_THROWS_WITH(train_face_model(t.dataset, options), Catch::Contains("still_patch_hidden_units must be in"));
  }
  SECTION("no fine texture regressor when asked for none, or without the texture regressor it follows") {
    FaceModelTrainingOptions options = t.options;
    options.train_profile_views = false;
    options.train_fine_texture_regressor = false;
    const FaceModelTraining plain = train_face_model(t.dataset, options);
    CHECK_FALSE(plain.model.texture_regressor.empty());
    CHECK(plain.model.fine_texture_regressor.empty());
    CHECK(plain.summary.fine_texture_regressor.training_fits == 0);
    CHECK_THAT(plain.report(), Catch::Contains("\nfine texture regressor: none\n"));
    options.train_fine_texture_regressor = true;
    options.train_texture_regressor = false;
    CHECK(train_face_model(t.dataset, options).model.fine_texture_regressor.empty());
    options.fine_texture_regressor.ridge = -1.0;
    CHECK_THROWS_WITH(train_face_model(t.dataset, options), Catch::Contains("ridge must be positive"));
  }
  SECTION("too few faces for a texture regressor, too few turned ones for profile views") {
    Dataset few = turned_blob_faces(12, 6);
    FaceModelTrainingOptions options = t.options;
    options.profile_views.min_faces = 30;
    options.train_start_regressor = false;
    const FaceModelTraining small = train_face_model(few, options);
    CHECK(small.model.texture_regressor.empty());
    CHECK(small.model.profiles.empty());
    REQUIRE(small.summary.warnings.size() == 1);
    CHECK(small.summary.warnings[0] ==
          "12 training faces, fewer than the 20 a texture regressor needs, so none is trained");
    CHECK_THAT(small.report(), Catch::Contains("profile views: none (" + std::to_string(small.summary.profile_faces) +
                                               " faces turned beyond 25 degrees, fewer than 30)"));
  }
  SECTION("no mean head: no profile views and no head pose of the model's own") {
    FaceModelTrainingOptions options = t.options;
    options.mean_head.clear();
    options.train_texture_regressor = false;
    const FaceModelTraining headless = train_face_model(t.dataset, options);
    CHECK(headless.model.head_pose.empty());
    CHECK(headless.model.profiles.empty());
    REQUIRE(headless.summary.warnings.size() == 1);
    CHECK_THAT(headless.summary.warnings[0], Catch::Contains("no profile views and no head pose of its own"));
    CHECK_THAT(headless.report(), Catch::Contains("mean 3D head: none"));
  }
}

TEST_CASE("face model training: the landmark refiner, cross-fitted, when asked for") {
  Dataset dataset = turned_blob_faces(30, 5);
  FaceModelTrainingOptions options = quick_options();
  const Sources& files = sources(dataset, options);
  options.mean_head = files.mean_head;
  options.initialiser_from = files.initialiser;
  options.train_profile_views = false;
  options.train_landmark_refiner = true;
  LandmarkRefinerTrainingOptions& refiner = options.landmark_refiner;
  refiner.cross_fit_folds = 2;
  refiner.fits_per_face = 1;
  refiner.levels = 2;
  refiner.trees_per_level = 5;
  refiner.feature_pool_size = 50;
  refiner.fit.windows = {15, 9};
  std::vector<std::string> stages;
  const FaceModelTraining training =
      train_face_model(dataset, options, [&](const std::string& stage, int, int) { stages.push_back(stage); });
  REQUIRE_FALSE(training.model.refiner.empty());
  CHECK(training.model.refiner.num_levels() == 2);
  // Every face fitted once, by the parts of the fold that did not train on it.
  CHECK(training.summary.landmark_refiner.training_fits == 30);
  CHECK(std::count_if(stages.begin(), stages.end(),
                      [](const std::string& s) { return s.find("landmark refiner: fold 2/2") == 0; }) > 0);
  CHECK(training.report().find("cross-fitted in 2 folds") != std::string::npos);
  // By default there is none.
  CHECK(trained().training.model.refiner.empty());
}

TEST_CASE("face model training: bad options and files are refused before any image is seen") {
  TempDir dir;
  FaceModelTrainingOptions options;
  options.shape.variance_fraction = 1.5;
  CHECK_THROWS_AS(FaceModelTrainer(options), Error);
  options = {};
  std::ofstream(dir / "garbage.ftm") << "not a model";
  options.base_model = dir / "garbage.ftm";
  CHECK_THROWS_WITH(FaceModelTrainer(options), Catch::Contains("garbage.ftm") && Catch::Contains("not a facetrack"));
  options = {};
  options.initialiser_from = dir / "missing.ftm";
  CHECK_THROWS_WITH(FaceModelTrainer(options), Catch::Contains("missing.ftm"));
  options = {};
  options.mean_head = dir / "head.txt";
  CHECK_THROWS_WITH(FaceModelTrainer(options), Catch::Contains("head.txt: 3D landmark file not found"));
  options = {};
  options.mirroring.label_x_offset = 20.0;
  CHECK_THROWS_WITH(FaceModelTrainer(options), Catch::Contains("x offset"));
  options = {};
  options.response_map_regressor.scale = 3;  // the default experts have 3 scales: 0, 1, 2
  CHECK_THROWS_WITH(FaceModelTrainer(options), Catch::Contains("response maps' regressor's scale must be below"));
  options.response_map_regressor.scale = -2;
  CHECK_THROWS_WITH(FaceModelTrainer(options), Catch::Contains("scale must be -1"));
  options = {};
  options.detector.frontal_cascade = dir / "no-cascade.xml";
  CHECK_THROWS_WITH(FaceModelTrainer(options), Catch::Contains("no-cascade.xml"));
  CHECK_THROWS_WITH(train_face_model(Dataset(), FaceModelTrainingOptions()), Catch::Contains("no training images"));
}

TEST_CASE("face model training: the detector's stages on real faces, and too few of them for a start regressor",
          "[shared]") {
  FACETRACK_REQUIRE_SHARED(data, "data/300w-train");
  FACETRACK_REQUIRE_SHARED(fit_list, "data/300w-train-fit.txt");
  // The first 12 faces of the fit split: fewer than a texture or start regressor needs.
  TempDir dir;
  {
    std::ifstream in(fit_list);
    std::ofstream list(dir / "list.txt");
    std::string name;
    for (int i = 0; i < 12 && std::getline(in, name); ++i) list << name << "\n";
  }
  DatasetOptions dataset_options;
  dataset_options.directory = data;
  dataset_options.list_file = dir / "list.txt";
  const Dataset dataset = load_dataset(dataset_options);
  FaceModelTrainingOptions options;
  options.patches.scales = {25.0};
  options.train_profile_views = false;
  const FaceModelTraining training = train_face_model(dataset, options);
  CHECK(training.model.initialiser.frontal().samples > 0);
  CHECK(training.model.start_regressor.empty());
  CHECK(training.model.texture_regressor.empty());
  bool start_warning = false;
  for (const auto& warning : training.summary.warnings)
    start_warning = start_warning || warning.find("a start regressor needs, so none is trained") != std::string::npos;
  CHECK(start_warning);
  // Mirrored, but 12 faces are too few to measure the labels' offset on: said, and mirrored at 0.
  CHECK_FALSE(training.summary.label_offset.measured());
  bool offset_warning = false;
  for (const auto& warning : training.summary.warnings)
    offset_warning = offset_warning || warning.find("too few faces of 68 points to measure the labels' x offset") == 0;
  CHECK(offset_warning);
  CHECK_THAT(
      training.report(),
      Catch::Contains("face detector: found ") &&
          Catch::Contains("mirrored copies: the labels 0.00 px right of their content (too few faces to measure it)"));
}
