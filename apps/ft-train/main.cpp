// ft-train: trains a facetrack face model from labelled images (iBUG .pts beside each image). The
// training is the library's (train_face_model, facetrack/track/face_model_training.hpp): this
// binds its options, loads the images and prints its report.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <functional>

#include "app_common.hpp"
#include "facetrack/core/dataset.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/track/face_model_training.hpp"

using namespace facetrack;

int main(int argc, char** argv) {
  CLI::App app{
      "ft-train: train a facetrack model from labelled face images: shape and texture PCA models, frontal and "
      "profile-view patch experts, the texture regressor, the detector-box initialiser and the start regressor"};
  DatasetOptions dataset;
  dataset.directory = apps::shared_data_root() / "data" / "300w-train";
  FaceModelTrainingOptions o;
  o.mean_head = apps::shared_data_root() / "avatars" / "ict-face" / "ibug68_mean_neutral.txt";
  std::filesystem::path out;
  const auto option = [&app](const std::string& name, auto& value, const std::string& help) {
    return app.add_option(name, value, help)->capture_default_str();
  };
  // --no-X: a flag that turns a field that is on by default off.
  const auto no_flag = [&app](const std::string& name, bool& field, const std::string& help) {
    app.add_flag_callback(
        name, [&field] { field = false; }, help);
  };

  option("--data", dataset.directory, "Folder of images with .pts files beside them");
  app.add_option("--list", dataset.list_file, "File of image names to use (default: every .pts in --data)");
  app.add_option("--out", out, "Model file to write (.ftm); an existing model is replaced")->required();
  option("--seed", o.patches.seed, "Seed for the random choices of training (negatives, held-out set)");
  app.add_flag("--skip-bad", dataset.skip_bad,
               "Report unusable images and train on the rest (default: stop at the first)");
  no_flag("--no-mirror", o.add_mirrored, "Do not add mirrored copies of the training data");
  option("--shape-variance", o.shape.variance_fraction, "Shape PCA: fraction of variance kept");
  option("--shape-max-modes", o.shape.max_modes, "Shape PCA: at most this many modes (0: no limit)");
  option("--texture-variance", o.texture.variance_fraction, "Texture PCA: fraction of variance kept");
  option("--texture-max-modes", o.texture.max_modes, "Texture PCA: at most this many modes (0: no limit)");
  option("--texture-iod", o.texture.frame_inter_ocular,
         "Texture frame resolution: pixels between the outer eye corners");
  apps::add_choice_option(app, "--texture-region", o.texture.region,
                          {{"eyes-lips", TextureRegion::EyesAndLips}, {"face", TextureRegion::Face}},
                          "Texture model region: eyes-lips (the paper's) or face (all 68 landmarks' hull; try it "
                          "with --texture-iod 20, docs/results.md)");
  option("--texture-margin", o.texture.region_margin,
         "Texture regions grown by this fraction of the inter-ocular distance");
  option("--patch-scales", o.patches.scales,
         "Patch expert reference scales, coarse to fine, as inter-ocular distances in pixels");
  option("--patch-size", o.patches.patch_size, "Patch expert size in pixels (odd)");
  option("--patch-channels", o.patches.channels,
         "Patch expert features: 1 = grey levels, 2 = grey levels and gradient magnitude");
  option("--scale-jitter", o.patches.scale_jitter,
         "Patch expert training faces are rescaled by up to this fraction at random");
  option("--rotation-jitter", o.patches.rotation_jitter,
         "Patch expert training faces are rotated by up to this many radians at random");
  option("--svm-cost", o.patches.svm_cost, "Linear SVM cost C of the patch experts");
  option("--close-negatives", o.patches.close_negatives,
         "Negatives 1.5-4 px from each landmark, per image (reference px)");
  option("--near-negatives", o.patches.near_negatives, "Negatives 4-10 px from each landmark, per image");
  option("--far-negatives", o.patches.far_negatives, "Negatives 10-20 px from each landmark, per image");
  option("--cascade", o.detector.frontal_cascade, "OpenCV cascade of the frontal face detector");
  option("--profile-yaw", o.profile_views.min_yaw_degrees,
         "Profile views: train them on the faces turned beyond this yaw (degrees), either way");
  option("--profile-min-faces", o.profile_views.min_faces,
         "Profile views: train none when fewer faces than this are turned that far");
  no_flag("--no-profile-views", o.train_profile_views, "Train no profile views (frontal patch experts only)");
  auto* landmarks_3d = option("--landmarks-3d", o.mean_head,
                              "3D landmarks of a mean head (ICT format): the training faces' yaw for the profile "
                              "views, and stored in the model for the head pose");
  app.add_option("--initialiser-from", o.initialiser_from,
                 "Take the detector-box initialiser from this model instead of running the detector over the "
                 "training images again (it depends only on the detector and the data), and its start regressor "
                 "when the shape models are the same");
  app.add_option("--base-model", o.base_model,
                 "Take the shape and texture models, patch experts, profile views and mean head from this model "
                 "and train only the detector-box initialiser, the start regressor and the texture regressor (for "
                 "another detector, to try their options, or to add a texture regressor to an older model)");
  option("--texture-regressor-starts", o.texture_regressor.starts_per_face,
         "Texture regressor: CLM fits per training face and per mirror, from starts near the truth");
  option("--texture-regressor-ridge", o.texture_regressor.ridge,
         "Texture regressor: ridge strength, relative to the features' mean energy");
  option("--texture-regressor-iod", o.texture_regressor.texture.frame_inter_ocular,
         "Texture regressor: inter-ocular distance of its texture frame (pixels)");
  no_flag("--no-texture-regressor-histograms", o.texture_regressor.features.gradient_histograms,
          "Texture regressor: read the texture's intensities only, without its gradient histograms");
  option("--texture-regressor-cell", o.texture_regressor.features.cell_size,
         "Texture regressor: side of a gradient histogram's cell (texture frame pixels)");
  option("--texture-regressor-bins", o.texture_regressor.features.orientation_bins,
         "Texture regressor: orientation bins of a gradient histogram (over 180 degrees)");
  option("--texture-regressor-histogram-weight", o.texture_regressor.features.histogram_weight,
         "Texture regressor: scale of the gradient histograms against the intensities");
  no_flag("--no-texture-regressor", o.train_texture_regressor,
          "Do not train the texture regressor (clm+aam then takes the paper's project-out step)");
  option("--start-global-stages", o.start_regressor.global_stages,
         "Start regressor: stages on the HOG of the whole face crop");
  option("--start-crop", o.start_regressor.crop_size, "Start regressor: global crop size in pixels (multiple of 8)");
  option("--start-face-fraction", o.start_regressor.face_fraction,
         "Start regressor: the mean face's larger side as a fraction of the global crop");
  option("--start-local-stages", o.start_regressor.local_stages,
         "Start regressor: stages on HOG blocks around the landmarks, after the global ones");
  option("--start-local-crop", o.start_regressor.local_crop_size,
         "Start regressor: local crop size in pixels (multiple of 8)");
  option("--start-local-face-fraction", o.start_regressor.local_face_fraction,
         "Start regressor: the mean face's larger side as a fraction of the local crop");
  option("--start-modes", o.start_regressor.shape_modes, "Start regressor: shape parameters predicted");
  option("--start-samples", o.start_regressor.starts_per_face,
         "Start regressor: training starts per face (the detector's and perturbed copies)");
  no_flag("--no-start-regressor", o.train_start_regressor,
          "Train no start regressor (the fitter starts from the box placement alone)");

  return apps::run_tool("ft-train", app, argc, argv, [&] {
    apps::validate_usage(dataset, o);
    apps::check_outputs({{"--data", dataset.directory},
                         {"--list", dataset.list_file},
                         {"--base-model", o.base_model},
                         {"--initialiser-from", o.initialiser_from},
                         {"--landmarks-3d", o.mean_head},
                         {"--cascade", o.detector.frontal_cascade}},
                        {{"--out", out}});
    apps::check_model_output(out, "SHAP");
    // The default mean head may be absent (then the model has none); a file given must exist.
    std::error_code ec;
    if (landmarks_3d->count() == 0 && !std::filesystem::is_regular_file(o.mean_head, ec)) {
      std::fprintf(stderr, "ft-train: warning: %s not found\n", o.mean_head.string().c_str());
      o.mean_head.clear();
    }
    // Every file is read and checked here, before the images and the minutes of training.
    const FaceModelTrainer trainer(o);
    std::fprintf(stderr, "loading %s ...\n", dataset.directory.string().c_str());
    const Dataset data = load_dataset(dataset);
    for (const auto& p : data.problems) std::fprintf(stderr, "skipped %s: %s\n", p.name.c_str(), p.reason.c_str());
    apps::StagedProgress progress;
    const FaceModelTraining training = trainer.train(data, std::ref(progress));
    progress.finish();
    for (const auto& warning : training.summary.warnings)
      std::fprintf(stderr, "ft-train: warning: %s\n", warning.c_str());
    training.model.save(out);
    std::printf("model written to %s\n%s", out.string().c_str(), training.report().c_str());
    return 0;
  });
}
