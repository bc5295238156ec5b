#include "facetrack/face_model.hpp"

#include <unistd.h>

#include <cstdlib>

#include "facetrack/error.hpp"
#include "facetrack/model_file.hpp"

namespace fs = std::filesystem;

namespace facetrack {

FaceModel FaceModel::load(const fs::path& path) {
  const ModelFile file = ModelFile::load(path);
  FaceModel model;
  model.shape = ShapeModel::read(file);
  model.patches = PatchExperts::read(file);
  model.initialiser = FaceInitialiser::read(file);
  if (file.has(make_tag("TEXR"))) model.texture = TextureModel::read(file);
  if (model.patches.num_landmarks() != model.shape.num_points())
    throw Error(path.string() + ": corrupt model (patch experts and shape model disagree on the landmarks)");
  if (!model.texture.empty() && model.texture.warp().reference().rows() != model.shape.num_points())
    throw Error(path.string() + ": corrupt model (texture frame and shape model disagree on the landmarks)");
  return model;
}

void FaceModel::save(const fs::path& path) const {
  ModelFile file;
  shape.write(file);
  if (!texture.empty()) texture.write(file);
  patches.write(file);
  initialiser.write(file);
  file.save(path);
}

fs::path default_model_path() {
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("FACETRACK_MODEL"); env && *env) return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    // <prefix>/bin/ft-track -> <prefix>/share/facetrack/models/face68.ftm
    candidates.push_back(exe.parent_path().parent_path() / "share" / "facetrack" / "models" / "face68.ftm");
  }
#ifdef FACETRACK_SOURCE_MODEL_DIR
  candidates.push_back(fs::path(FACETRACK_SOURCE_MODEL_DIR) / "face68.ftm");
#endif
  for (const auto& c : candidates)
    if (fs::is_regular_file(c, ec)) return c;
  std::string looked;
  for (const auto& c : candidates) looked += " " + c.string();
  throw Error("no model given and the shipped model was not found (looked at:" + looked +
              "); pass --model or set FACETRACK_MODEL");
}

}  // namespace facetrack
