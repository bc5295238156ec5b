// ft-inspect: prints what a facetrack model file holds, and draws its figures.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>

#include "app_common.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/core/output_file.hpp"
#include "facetrack/models/model_figures.hpp"
#include "facetrack/retarget/animation_prior.hpp"
#include "facetrack/track/face_model_training.hpp"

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
    // A face model, or its first parts alone (a shape model, with or without the texture).
    FaceModel model;
    if (file.has(PatchExperts::kSectionTag)) {
      model = FaceModel::read(file);
    } else {
      model.shape = ShapeModel::read(file);
      if (file.has(TextureModel::kSectionTag)) model.texture = TextureModel::read(file);
      if (file.has(TextureRegressor::kSectionTag)) model.texture_regressor = TextureRegressor::read(file);
    }
    std::printf("%s", face_model_report(model).c_str());
    if (!model.texture.empty()) {
      const TextureModel& texture = model.texture;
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
