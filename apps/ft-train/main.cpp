// ft-train: trains a facetrack model from labelled images (iBUG .pts beside each image).

#include <CLI/CLI.hpp>
#include <cstdio>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <optional>

#include "app_common.hpp"
#include "facetrack/core/dataset.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/fit/texture_regressor_training.hpp"
#include "facetrack/models/shape_model_training.hpp"
#include "facetrack/models/texture_model_training.hpp"
#include "facetrack/patches/patch_expert_training.hpp"
#include "facetrack/track/face_detector.hpp"
#include "facetrack/track/face_model.hpp"
#include "facetrack/track/profile_views.hpp"

using namespace facetrack;

int main(int argc, char** argv) {
  CLI::App app{
      "ft-train: train a facetrack model from labelled face images: shape and texture PCA models, frontal and "
      "profile-view patch experts, the texture regressor, the detector-box initialiser and the start regressor"};
  DatasetOptions dataset_options;
  dataset_options.directory = apps::shared_data_root() / "data" / "300w-train";
  ShapeModelTrainingOptions shape_options;
  TextureModelTrainingOptions texture_options;
  PatchTrainingOptions patch_options;
  FaceDetectorOptions detector_options;
  std::filesystem::path out;

  app.add_option("--data", dataset_options.directory, "Folder of images with .pts files beside them")
      ->capture_default_str();
  app.add_option("--list", dataset_options.list_file, "File of image names to use (default: every .pts in --data)");
  app.add_option("--out", out, "Model file to write (.ftm); an existing model is replaced")->required();
  app.add_option("--seed", patch_options.seed, "Seed for the random choices of training (negatives, held-out set)")
      ->capture_default_str();
  app.add_flag("--skip-bad", dataset_options.skip_bad,
               "Report unusable images and train on the rest (default: stop at the first)");
  app.add_option("--shape-variance", shape_options.variance_fraction, "Shape PCA: fraction of variance kept")
      ->capture_default_str();
  app.add_option("--shape-max-modes", shape_options.max_modes, "Shape PCA: at most this many modes (0: no limit)")
      ->capture_default_str();
  app.add_option("--texture-variance", texture_options.variance_fraction, "Texture PCA: fraction of variance kept")
      ->capture_default_str();
  app.add_option("--texture-max-modes", texture_options.max_modes, "Texture PCA: at most this many modes (0: no limit)")
      ->capture_default_str();
  app.add_option("--texture-iod", texture_options.frame_inter_ocular,
                 "Texture frame resolution: pixels between the outer eye corners")
      ->capture_default_str();
  apps::add_choice_option(app, "--texture-region", texture_options.region,
                          {{"eyes-lips", TextureRegion::EyesAndLips}, {"face", TextureRegion::Face}},
                          "Texture model region: eyes-lips (the paper's) or face (all 68 landmarks' hull; try it "
                          "with --texture-iod 20, docs/results.md)");
  app.add_option("--texture-margin", texture_options.region_margin,
                 "Texture regions grown by this fraction of the inter-ocular distance")
      ->capture_default_str();
  app.add_option("--patch-scales", patch_options.scales,
                 "Patch expert reference scales, coarse to fine, as inter-ocular distances in pixels")
      ->capture_default_str();
  app.add_option("--patch-size", patch_options.patch_size, "Patch expert size in pixels (odd)")->capture_default_str();
  app.add_option("--patch-channels", patch_options.channels,
                 "Patch expert features: 1 = grey levels, 2 = grey levels and gradient magnitude")
      ->capture_default_str();
  app.add_option("--scale-jitter", patch_options.scale_jitter,
                 "Patch expert training faces are rescaled by up to this fraction at random")
      ->capture_default_str();
  app.add_option("--rotation-jitter", patch_options.rotation_jitter,
                 "Patch expert training faces are rotated by up to this many radians at random")
      ->capture_default_str();
  app.add_option("--svm-cost", patch_options.svm_cost, "Linear SVM cost C of the patch experts")->capture_default_str();
  app.add_option("--close-negatives", patch_options.close_negatives,
                 "Negatives 1.5-4 px from each landmark, per image (reference px)")
      ->capture_default_str();
  app.add_option("--near-negatives", patch_options.near_negatives, "Negatives 4-10 px from each landmark, per image")
      ->capture_default_str();
  app.add_option("--far-negatives", patch_options.far_negatives, "Negatives 10-20 px from each landmark, per image")
      ->capture_default_str();
  app.add_option("--cascade", detector_options.frontal_cascade, "OpenCV cascade of the frontal face detector")
      ->capture_default_str();
  ProfileViewOptions profile_options;
  bool no_profile_views = false;
  std::filesystem::path landmarks_3d = apps::shared_data_root() / "avatars" / "ict-face" / "ibug68_mean_neutral.txt";
  app.add_option("--profile-yaw", profile_options.min_yaw_degrees,
                 "Profile views: train them on the faces turned beyond this yaw (degrees), either way")
      ->capture_default_str();
  app.add_option("--profile-min-faces", profile_options.min_faces,
                 "Profile views: train none when fewer faces than this are turned that far")
      ->capture_default_str();
  app.add_flag("--no-profile-views", no_profile_views, "Train no profile views (frontal patch experts only)");
  auto* landmarks_3d_option =
      app.add_option(
             "--landmarks-3d", landmarks_3d,
             "3D landmarks of a mean head (ICT format), to estimate the training faces' yaw for the profile views")
          ->capture_default_str();
  std::filesystem::path initialiser_from;
  app.add_option("--initialiser-from", initialiser_from,
                 "Take the detector-box initialiser from this model instead of running the detector over the "
                 "training images again (it depends only on the detector and the data), and its start regressor "
                 "when the shape models are the same");
  std::filesystem::path base_model;
  app.add_option(
      "--base-model", base_model,
      "Take the shape and texture models, patch experts and profile views from this model and train only "
      "the detector-box initialiser, the start regressor and the texture regressor (for another detector, to "
      "try their options, or to add a texture regressor to an older model)");
  TextureRegressorTrainingOptions texture_regressor_options;
  bool no_texture_regressor = false;
  app.add_option("--texture-regressor-starts", texture_regressor_options.starts_per_face,
                 "Texture regressor: CLM fits per training face and per mirror, from starts near the truth")
      ->capture_default_str();
  app.add_option("--texture-regressor-ridge", texture_regressor_options.ridge,
                 "Texture regressor: ridge strength, relative to the features' mean energy")
      ->capture_default_str();
  app.add_option("--texture-regressor-iod", texture_regressor_options.texture.frame_inter_ocular,
                 "Texture regressor: inter-ocular distance of its texture frame (pixels)")
      ->capture_default_str();
  bool no_texture_histograms = false;
  app.add_flag("--no-texture-regressor-histograms", no_texture_histograms,
               "Texture regressor: read the texture's intensities only, without its gradient histograms");
  app.add_option("--texture-regressor-cell", texture_regressor_options.features.cell_size,
                 "Texture regressor: side of a gradient histogram's cell (texture frame pixels)")
      ->capture_default_str();
  app.add_option("--texture-regressor-bins", texture_regressor_options.features.orientation_bins,
                 "Texture regressor: orientation bins of a gradient histogram (over 180 degrees)")
      ->capture_default_str();
  app.add_option("--texture-regressor-histogram-weight", texture_regressor_options.features.histogram_weight,
                 "Texture regressor: scale of the gradient histograms against the intensities")
      ->capture_default_str();
  app.add_flag("--no-texture-regressor", no_texture_regressor,
               "Do not train the texture regressor (clm+aam then takes the paper's project-out step)");
  StartRegressorOptions start_options;
  bool no_start_regressor = false;
  app.add_option("--start-global-stages", start_options.global_stages,
                 "Start regressor: stages on the HOG of the whole face crop")
      ->capture_default_str();
  app.add_option("--start-crop", start_options.crop_size, "Start regressor: global crop size in pixels (multiple of 8)")
      ->capture_default_str();
  app.add_option("--start-face-fraction", start_options.face_fraction,
                 "Start regressor: the mean face's larger side as a fraction of the global crop")
      ->capture_default_str();
  app.add_option("--start-local-stages", start_options.local_stages,
                 "Start regressor: stages on HOG blocks around the landmarks, after the global ones")
      ->capture_default_str();
  app.add_option("--start-local-crop", start_options.local_crop_size,
                 "Start regressor: local crop size in pixels (multiple of 8)")
      ->capture_default_str();
  app.add_option("--start-local-face-fraction", start_options.local_face_fraction,
                 "Start regressor: the mean face's larger side as a fraction of the local crop")
      ->capture_default_str();
  app.add_option("--start-modes", start_options.shape_modes, "Start regressor: shape parameters predicted")
      ->capture_default_str();
  app.add_option("--start-samples", start_options.starts_per_face,
                 "Start regressor: training starts per face (the detector's and perturbed copies)")
      ->capture_default_str();
  app.add_flag("--no-start-regressor", no_start_regressor,
               "Train no start regressor (the fitter starts from the box placement alone)");
  bool no_mirror = false;
  app.add_flag("--no-mirror", no_mirror, "Do not add mirrored copies of the training data");
  return apps::run_tool("ft-train", app, argc, argv, [&] {
    shape_options.add_mirrored = texture_options.add_mirrored = patch_options.add_mirrored =
        texture_regressor_options.add_mirrored = !no_mirror;
    texture_regressor_options.features.gradient_histograms = !no_texture_histograms;
    apps::validate_usage(dataset_options, shape_options, texture_options, patch_options, profile_options,
                         detector_options, start_options, texture_regressor_options);
    // Everything that can be refused is refused here, before the minutes of training.
    apps::check_outputs({{"--data", dataset_options.directory},
                         {"--list", dataset_options.list_file},
                         {"--base-model", base_model},
                         {"--initialiser-from", initialiser_from},
                         {"--landmarks-3d", landmarks_3d},
                         {"--cascade", detector_options.frontal_cascade}},
                        {{"--out", out}});
    apps::check_model_output(out, ShapeModel::kSectionTag);
    std::error_code ec;
    if (landmarks_3d_option->count() > 0 && !std::filesystem::is_regular_file(landmarks_3d, ec))
      throw Error(landmarks_3d.string() + ": --landmarks-3d: no such file");
    FaceModel model;
    if (!base_model.empty()) {
      model = FaceModel::load(base_model);
      model.start_regressor = {};
    }
    std::optional<FaceModel> initialiser_source;
    if (!initialiser_from.empty()) {
      initialiser_source = FaceModel::load(initialiser_from);
    } else {
      const FaceDetector check(detector_options);  // a cascade that does not load fails here
    }

    std::fprintf(stderr, "loading %s ...\n", dataset_options.directory.string().c_str());
    const Dataset dataset = load_dataset(dataset_options);
    for (const auto& p : dataset.problems) std::fprintf(stderr, "skipped %s: %s\n", p.name.c_str(), p.reason.c_str());

    int profile_faces = -1;  // -1: profile views not attempted (or taken from the base model)
    if (base_model.empty()) {
      apps::Progress shape_progress("shape model", 1);
      std::vector<Shape2D> shapes;
      for (const auto& item : dataset.items) shapes.push_back(item.shape);
      model.shape = train_shape_model(shapes, shape_options);
      shape_progress.finish();

      apps::Progress texture_progress("texture model: sampling images", static_cast<int>(dataset.items.size()));
      model.texture = train_texture_model(dataset.items, model.shape, texture_options,
                                          [&](int done, int) { texture_progress.update(done); });
      texture_progress.finish();

      apps::StagedProgress patch_progress;
      model.patches = train_patch_experts(dataset.items, model.shape, patch_options, std::ref(patch_progress));
      patch_progress.finish();

      if (!no_profile_views) {
        if (!std::filesystem::is_regular_file(landmarks_3d, ec)) {
          std::fprintf(stderr, "ft-train: warning: %s not found, so no profile views\n", landmarks_3d.string().c_str());
        } else {
          const HeadPoseEstimator head_pose = HeadPoseEstimator::load_ict_landmarks(landmarks_3d);
          apps::StagedProgress view_progress;
          model.profiles = train_profile_views(dataset.items, model.shape, head_pose, patch_options, profile_options,
                                               std::ref(view_progress));
          view_progress.finish();
          profile_faces = model.profiles.training_faces;
        }
      }
    }
    const ShapeModel& shape_model = model.shape;
    const TextureModel& texture_model = model.texture;

    // A base model's regressor is replaced too: it belongs to the patch experts' fits.
    TextureRegressorSummary texture_regressor_summary;
    model.texture_regressor = {};
    if (!no_texture_regressor && dataset.items.size() < static_cast<std::size_t>(kTextureRegressorMinFaces)) {
      std::fprintf(stderr,
                   "ft-train: warning: %zu training faces, fewer than the %d a texture regressor needs, so none is "
                   "trained\n",
                   dataset.items.size(), kTextureRegressorMinFaces);
    } else if (!no_texture_regressor) {
      apps::Progress progress("texture regressor: CLM fits of the training faces",
                              static_cast<int>(dataset.items.size()));
      model.texture_regressor =
          train_texture_regressor(dataset.items, shape_model, model.patches, texture_regressor_options,
                                  &texture_regressor_summary, [&](int done, int) { progress.update(done); });
      progress.finish();
    }

    StartRegressorSummary start_summary;
    if (initialiser_source) {
      const FaceModel& source = *initialiser_source;
      model.initialiser = source.initialiser;
      // The start regressor predicts shape parameters, so it only fits the shape model it was
      // trained with (the placement depends on the detector and the data alone).
      const auto same = [](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
        return a.rows() == b.rows() && a.cols() == b.cols() && a == b;
      };
      const bool same_shape_model =
          same(source.shape.mean(), shape_model.mean()) && same(source.shape.basis(), shape_model.basis());
      if (!no_start_regressor && !source.start_regressor.empty()) {
        if (same_shape_model)
          model.start_regressor = source.start_regressor;
        else
          std::fprintf(stderr,
                       "ft-train: warning: %s's start regressor belongs to another shape model, so none is "
                       "copied\n",
                       initialiser_from.string().c_str());
      }
    } else {
      apps::Progress detector_progress("face detector on the training images", static_cast<int>(dataset.items.size()));
      std::vector<std::optional<FaceDetection>> detections;
      model.initialiser = train_face_initialiser(
          dataset.items, shape_model, detector_options, [&](int done, int) { detector_progress.update(done); },
          &detections);
      detector_progress.finish();
      std::vector<StartTrainingFace> faces;
      for (std::size_t i = 0; i < dataset.items.size(); ++i)
        if (detections[i]) faces.push_back({&dataset.items[i], model.initialiser.initial(*detections[i])});
      start_options.add_mirrored = !no_mirror;
      if (!no_start_regressor && faces.size() < static_cast<std::size_t>(kStartRegressorMinFaces)) {
        std::fprintf(stderr,
                     "ft-train: warning: the detector found %zu training faces, fewer than the %d a start "
                     "regressor needs, so none is trained\n",
                     faces.size(), kStartRegressorMinFaces);
      } else if (!no_start_regressor) {
        apps::Progress start_progress("start regressor stages",
                                      start_options.global_stages + start_options.local_stages);
        model.start_regressor = train_start_regressor(faces, shape_model, start_options, &start_summary,
                                                      [&](int done, int) { start_progress.update(done); });
        start_progress.finish();
      }
    }

    model.save(out);

    std::printf("model written to %s\n", out.string().c_str());
    std::printf("training images: %zu used, %zu skipped\n", dataset.items.size(), dataset.problems.size());
    for (const auto& p : dataset.problems) std::printf("  skipped %s: %s\n", p.name.c_str(), p.reason.c_str());
    std::printf("shape model: %d points, %d modes, %.1f%% of variance kept, %d training shapes%s\n",
                shape_model.num_points(), shape_model.num_modes(), 100.0 * shape_model.variance_fraction(),
                shape_model.training_shapes(), shape_options.add_mirrored ? " (with mirrors)" : "");
    std::printf("texture model: %d x %d frame, %d triangles, %d texture pixels, %d modes, %.1f%% of variance kept\n",
                texture_model.warp().frame_size().width, texture_model.warp().frame_size().height,
                static_cast<int>(texture_model.warp().triangles().size()), texture_model.num_pixels(),
                texture_model.num_modes(), 100.0 * texture_model.variance_fraction());
    if (model.texture_regressor.empty())
      std::printf("texture regressor: none\n");
    else if (texture_regressor_summary.training_fits > 0)
      std::printf("texture regressor: %d training fits, on %s; their NME %.2f%% -> %.2f%% with the correction\n",
                  texture_regressor_summary.training_fits, to_string(model.texture_regressor.feature_options()).c_str(),
                  100.0 * texture_regressor_summary.fitted_nme, 100.0 * texture_regressor_summary.corrected_nme);
    std::printf("patch experts: %d landmarks x %d scales (IOD", model.patches.num_landmarks(),
                model.patches.num_scales());
    for (int s = 0; s < model.patches.num_scales(); ++s) std::printf(" %g", model.patches.scale(s).frame.inter_ocular);
    std::printf(" px), %d x %d patches, %d feature channel%s\n", model.patches.patch_size(), model.patches.patch_size(),
                model.patches.num_channels(), model.patches.num_channels() == 1 ? "" : "s");
    if (!base_model.empty())
      std::printf("profile views: %s (from %s)\n", model.profiles.empty() ? "none" : "yes",
                  base_model.string().c_str());
    else if (profile_faces < 0)
      std::printf("profile views: not trained\n");
    else if (model.profiles.empty())
      std::printf("profile views: none (%d faces turned beyond %g degrees, fewer than %d)\n", profile_faces,
                  profile_options.min_yaw_degrees, profile_options.min_faces);
    else
      std::printf("profile views: yaw beyond +-%g degrees, %d faces per view (mirrored to each side)\n",
                  profile_options.min_yaw_degrees, profile_faces);
    if (model.start_regressor.empty()) {
      std::printf("start regressor: none\n");
    } else {
      std::printf("start regressor: %d global and %d local stages, %d shape modes",
                  model.start_regressor.num_stages(StartRegressorStage::Kind::Global),
                  model.start_regressor.num_stages(StartRegressorStage::Kind::Local),
                  model.start_regressor.shape_modes());
      if (!start_summary.held_out_nme.empty()) {
        std::printf(", held-out start NME");
        for (double nme : start_summary.held_out_nme) std::printf(" %.2f%%", 100.0 * nme);
        std::printf(" (%d training starts)", start_summary.training_starts);
      }
      std::printf("\n");
    }
    std::printf("face detector: found %.1f%% of the training faces (%d frontal, %d profile boxes learned from)\n",
                100.0 * model.initialiser.training_detection_rate(), model.initialiser.frontal().samples,
                model.initialiser.profile().samples);
    return 0;
  });
}
