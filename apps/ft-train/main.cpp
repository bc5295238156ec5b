// ft-train: trains a face model from labelled images (iBUG .pts beside each image) with the library's
// train_face_model (facetrack/track/face_model_training.hpp): binds its options, loads the images.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <functional>

#include "app_common.hpp"
#include "facetrack/core/dataset.hpp"
#include "facetrack/track/face_model_training.hpp"
#include "training_options.hpp"

using namespace facetrack;
using facetrack::apps::Bind;

namespace {

int train(const DatasetOptions& dataset, FaceModelTrainingOptions o, const std::filesystem::path& out,
          bool mean_head_given) {
  apps::validate_usage(dataset, o);
  apps::check_outputs({{"--data", dataset.directory},
                       {"--list", dataset.list_file},
                       {"--base-model", o.base_model},
                       {"--initialiser-from", o.initialiser_from},
                       {"--landmarks-3d", o.mean_head},
                       {"--cascade", o.detector.frontal_cascade}},
                      {{"--out", out}});
  apps::check_model_output(out, ShapeModel::kSectionTag);
  // The default mean head may be absent (then the model has none); a file given must exist.
  if (std::error_code ec; !mean_head_given && !std::filesystem::is_regular_file(o.mean_head, ec)) {
    std::fprintf(stderr, "ft-train: warning: %s not found\n", o.mean_head.string().c_str());
    o.mean_head.clear();
  }
  const FaceModelTrainer trainer(o);  // reads and checks every file, before the images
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
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "ft-train: train a facetrack model from labelled face images: shape and texture PCA models, frontal and "
      "profile-view patch experts, the texture regressor, the detector-box initialiser, the start regressor and the "
      "landmark refiner"};
  DatasetOptions dataset;
  dataset.directory = apps::shared_data_root() / "data" / "300w-train";
  FaceModelTrainingOptions o;
  o.mean_head = apps::shared_data_root() / "avatars" / "ict-face" / "ibug68_mean_neutral.txt";
  std::filesystem::path out;
  const Bind bind{app};
  bind("--data", dataset.directory, "Folder of images with .pts files beside them");
  app.add_option("--list", dataset.list_file, "File of image names to use (default: every .pts in --data)");
  app.add_option("--out", out, "Model file to write (.ftm); an existing model is replaced")->required();
  bind("--seed", o.patches.seed, "Seed for the random choices of training (negatives, held-out set)");
  app.add_flag("--skip-bad", dataset.skip_bad,
               "Report unusable images and train on the rest (default: stop at the first)");
  bind.no("--no-mirror", o.mirroring.enabled, "Do not add mirrored copies of the training data");
  app.add_option_function<double>(
         "--label-x-offset",
         [&o](double pixels) {
           o.mirroring.label_x_offset = pixels;
           o.measure_label_x_offset = false;
         },
         "Pixels right of their content the images are labelled, for the mirrored copies (default: measured on "
         "the training images; about 1.0 for 300-W's photos in ../shared)")
      ->type_name("PX");
  const CLI::Option* mean_head = bind("--landmarks-3d", o.mean_head,
                                      "3D landmarks of a mean head (ICT format): the training faces' yaw for the "
                                      "profile views, and stored in the model for the head pose");
  app.add_option("--base-model", o.base_model,
                 "Take the shape and texture models, patch experts, profile views and mean head from this model "
                 "and train only the detector-box initialiser, the start regressor and the texture regressor (for "
                 "another detector, to try their options, or to add a texture regressor to an older model)");
  app.add_option("--initialiser-from", o.initialiser_from,
                 "Take the detector-box initialiser from this model instead of running the detector over the "
                 "training images again (it depends only on the detector and the data), and its start regressor; "
                 "when the shape models differ the detector is run after all, to train a start regressor");
  apps::bind_model_options(bind, o);
  apps::bind_regressor_options(bind, o);
  return apps::run_tool("ft-train", app, argc, argv, [&] { return train(dataset, o, out, mean_head->count() > 0); });
}
