// ft-train: trains a facetrack model from labelled images (iBUG .pts beside each image).

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "app_common.hpp"
#include "facetrack/dataset.hpp"
#include "facetrack/model_file.hpp"
#include "facetrack/shape_model_training.hpp"
#include "facetrack/texture_model_training.hpp"

using namespace facetrack;

int main(int argc, char** argv) {
  CLI::App app{"ft-train: train a facetrack model (shape and texture PCA models) from labelled face images"};
  DatasetOptions dataset_options;
  dataset_options.directory = apps::shared_data_root() / "data" / "300w-train";
  ShapeModelTrainingOptions shape_options;
  TextureModelTrainingOptions texture_options;
  std::filesystem::path out;
  unsigned seed = 1;

  app.add_option("--data", dataset_options.directory, "Folder of images with .pts files beside them")
      ->capture_default_str();
  app.add_option("--list", dataset_options.list_file, "File of image names to use (default: every .pts in --data)");
  app.add_option("--out", out, "Model file to write (.ftm); an existing model is replaced")->required();
  app.add_option("--seed", seed, "Seed for the random choices of training (sampling)")->capture_default_str();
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
  app.add_option("--texture-margin", texture_options.region_margin,
                 "Eye and lip regions grown by this fraction of the inter-ocular distance")
      ->capture_default_str();
  bool no_mirror = false;
  app.add_flag("--no-mirror", no_mirror, "Do not add mirrored copies of the training data");
  CLI11_PARSE(app, argc, argv);

  return apps::run_tool("ft-train", [&] {
    shape_options.add_mirrored = texture_options.add_mirrored = !no_mirror;
    dataset_options.validate();
    shape_options.validate();
    texture_options.validate();
    apps::check_model_output(out);
    (void)seed;  // nothing in the PCA models is random; the patch experts will use it

    std::fprintf(stderr, "loading %s ...\n", dataset_options.directory.string().c_str());
    const Dataset dataset = load_dataset(dataset_options);
    for (const auto& p : dataset.problems) std::fprintf(stderr, "skipped %s: %s\n", p.name.c_str(), p.reason.c_str());

    apps::Progress shape_progress("shape model", 1);
    std::vector<Shape2D> shapes;
    for (const auto& item : dataset.items) shapes.push_back(item.shape);
    const ShapeModel shape_model = train_shape_model(shapes, shape_options);
    shape_progress.finish();

    apps::Progress texture_progress("texture model: sampling images", static_cast<int>(dataset.items.size()));
    const TextureModel texture_model = train_texture_model(dataset.items, shape_model, texture_options,
                                                           [&](int done, int) { texture_progress.update(done); });
    texture_progress.finish();

    ModelFile file;
    shape_model.write(file);
    texture_model.write(file);
    file.save(out);

    std::printf("model written to %s\n", out.string().c_str());
    std::printf("training images: %zu used, %zu skipped\n", dataset.items.size(), dataset.problems.size());
    for (const auto& p : dataset.problems) std::printf("  skipped %s: %s\n", p.name.c_str(), p.reason.c_str());
    std::printf("shape model: %d points, %d modes, %.1f%% of variance kept, %d training shapes%s\n",
                shape_model.num_points(), shape_model.num_modes(), 100.0 * shape_model.variance_fraction(),
                shape_model.training_shapes(), shape_options.add_mirrored ? " (with mirrors)" : "");
    std::printf("texture model: %d x %d frame, %d triangles, %d eye/lip pixels, %d modes, %.1f%% of variance kept\n",
                texture_model.warp().frame_size().width, texture_model.warp().frame_size().height,
                static_cast<int>(texture_model.warp().triangles().size()), texture_model.num_pixels(),
                texture_model.num_modes(), 100.0 * texture_model.variance_fraction());
    return 0;
  });
}
