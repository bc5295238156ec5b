// ft-inspect: prints what a facetrack model file holds, and draws its figures.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>

#include "app_common.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/core/output_file.hpp"
#include "facetrack/models/model_figures.hpp"
#include "facetrack/models/shape_model.hpp"
#include "facetrack/models/texture_model.hpp"
#include "facetrack/models/texture_regressor.hpp"
#include "facetrack/retarget/animation_prior.hpp"

using namespace facetrack;

namespace {

void write_png(const std::filesystem::path& path, const cv::Mat& image) {
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(".png", image, bytes)) throw Error(path.string() + ": PNG encoding failed");
  write_file_atomically(path, bytes);
  std::printf("wrote %s\n", path.string().c_str());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ft-inspect: describe a facetrack model file (a face model or an animation prior) and draw its figures"};
  std::filesystem::path model_path;
  std::filesystem::path figures;
  app.add_option("model", model_path, "Model file (.ftm)")->required();
  app.add_option("--figures", figures,
                 "Folder to write shape_model.png (mean shape, triangulation, texture mask) and "
                 "texture_model.png (mean texture and first modes at -/+2 sd)");
  return apps::run_tool("ft-inspect", app, argc, argv, [&] {
    const ModelFile file = ModelFile::load(model_path);
    std::printf("%s: facetrack model, format version %u\n", model_path.string().c_str(), ModelFile::kFormatVersion);
    for (const auto& s : file.sections())
      std::printf("  section %s v%u, %zu bytes\n", tag_string(s.tag).c_str(), s.version, s.payload.size());
    if (file.has(AnimationPrior::kSectionTag) && !file.has(ShapeModel::kSectionTag)) {
      const AnimationPrior prior = AnimationPrior::read(file);
      std::printf("animation prior: %d components, h = %d, %zu blendshapes\n%s\n", prior.num_components(),
                  prior.history(), prior.names().size(), prior.description().c_str());
      if (!figures.empty()) throw Error(model_path.string() + ": an animation prior has no figures to draw");
      return 0;
    }
    const ShapeModel shape = ShapeModel::read(file);
    std::printf("shape model: %d points, %d modes, %.1f%% of variance, %d training shapes\n", shape.num_points(),
                shape.num_modes(), 100 * shape.variance_fraction(), shape.training_shapes());
    if (file.has(TextureRegressor::kSectionTag)) {
      const TextureRegressor regressor = TextureRegressor::read(file);
      const TextureModel& frame = regressor.texture();
      std::printf("texture regressor: %d x %d frame, %d pixels, %d features (%s), %d landmarks, %d training fits\n",
                  frame.warp().frame_size().width, frame.warp().frame_size().height, regressor.num_pixels(),
                  regressor.num_features(), to_string(regressor.feature_options()).c_str(), regressor.num_points(),
                  regressor.training_fits());
    }
    if (file.has(TextureModel::kSectionTag)) {
      const TextureModel texture = TextureModel::read(file);
      std::printf("texture model: %d x %d frame, %zu triangles, %d pixels, %d modes, %.1f%% of variance, %d images\n",
                  texture.warp().frame_size().width, texture.warp().frame_size().height,
                  texture.warp().triangles().size(), texture.num_pixels(), texture.num_modes(),
                  100 * texture.variance_fraction(), texture.training_images());
      if (!figures.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(figures, ec);
        if (!std::filesystem::is_directory(figures, ec))
          throw Error(figures.string() + ": --figures must be a folder (it is a file, or cannot be made)");
        apps::check_outputs({{"model", model_path}},
                            {{"--figures", figures / "shape_model.png"}, {"--figures", figures / "texture_model.png"}});
        write_png(figures / "shape_model.png", draw_shape_figure(texture));
        write_png(figures / "texture_model.png", draw_texture_figure(texture));
      }
    } else if (!figures.empty()) {
      throw Error(model_path.string() + ": no texture model, so no figures to draw");
    }
    return 0;
  });
}
