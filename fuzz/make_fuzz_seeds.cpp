// Writes the harnesses' seed corpora (fuzz/README.md), made from our real files: the shipped
// models (models/), the shared data (../shared: .pts files, the ICT avatar) and what our writers
// make from them. Run by scripts/fuzz.sh; nothing it writes is committed.
//
//   make_fuzz_seeds SHARED_DATA MODELS_FOLDER OUT_FOLDER
//
// OUT_FOLDER/<harness>/ gets the seeds of each harness (the names of fuzz/fuzz_*.cpp).

#include <tiny_gltf.h>
#include <zlib.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/core/results_csv.hpp"
#include "facetrack/core/tracking_csv.hpp"
#include "facetrack/retarget/animation_prior.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/gltf_animation.hpp"
#include "facetrack/track/face_model.hpp"

namespace fs = std::filesystem;
using namespace facetrack;

namespace {

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spit(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
}

void append_u32(std::string& out, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) out += static_cast<char>(v >> (8 * k));
}

// A model file holding `sections` as they are (the container of docs/model-format.md).
std::string container(const std::vector<const ModelSection*>& sections) {
  std::string bytes(ModelFile::kMagic.begin(), ModelFile::kMagic.end());
  append_u32(bytes, ModelFile::kFormatVersion);
  append_u32(bytes, static_cast<std::uint32_t>(sections.size()));
  for (const ModelSection* s : sections) {
    bytes.append(s->tag.begin(), s->tag.end());
    append_u32(bytes, s->version);
    append_u32(bytes, static_cast<std::uint32_t>(s->payload.size()));
    append_u32(bytes, 0);  // the u64 size's high word
    bytes.append(s->payload.begin(), s->payload.end());
  }
  const auto* data = reinterpret_cast<const Bytef*>(bytes.data());
  append_u32(bytes, static_cast<std::uint32_t>(crc32(crc32(0L, Z_NULL, 0), data, static_cast<uInt>(bytes.size()))));
  return bytes;
}

// Patch experts of the first scale only, of its first channel, and the middle 5 x 5 of each
// template: the same layout in a thirtieth of the bytes.
PatchExperts first_scale(const PatchExperts& experts) {
  constexpr int kSide = 5;
  const int margin = (experts.patch_size() - kSide) / 2;
  PatchScale scale = experts.scale(0);
  for (PatchExpert& expert : scale.experts)
    expert.weights = {expert.weights[0](cv::Rect(margin, margin, kSide, kSide)).clone()};
  return PatchExperts(kSide, 1, {scale});
}

// The shipped face model cut down to small sections (a few modes, one patch scale, a texture
// regressor over 40 pixels, one start-regressor stage on a 32-pixel crop), written by our writer:
// the same layouts in some 80 KB instead of 3.3 MB, so that the fuzzer mutates it quickly (and
// AddressSanitizer's allocator serves it from its caches, under 128 KB).
FaceModel small_face_model(const FaceModel& real) {
  constexpr int kModes = 4, kPixels = 40, kCrop = 32;
  FaceModel small;
  const ShapeModel& shape = real.shape;
  small.shape = ShapeModel(shape.mean(), shape.basis().leftCols(kModes), shape.eigenvalues().head(kModes),
                           shape.variance_fraction(), shape.training_shapes());
  const TextureModel& texture = real.texture;
  small.texture = TextureModel(texture.warp(), texture.mask_pixels(), texture.mean(), texture.basis().leftCols(2),
                               texture.eigenvalues().head(2), texture.variance_fraction(), texture.training_images());
  const TextureRegressor& regressor = real.texture_regressor;
  const TextureModel& frame = regressor.texture();
  const std::vector<int> mask(frame.mask_pixels().begin(), frame.mask_pixels().begin() + kPixels);
  const TextureModel small_frame(frame.warp(), mask, frame.mean().head(kPixels), Eigen::MatrixXf(kPixels, 0),
                                 Eigen::VectorXf(0));
  TextureFeatureOptions intensities;
  intensities.gradient_histograms = false;
  Eigen::MatrixXf weights(kPixels + 1, regressor.weights().cols());
  weights << regressor.weights().topRows(kPixels), regressor.weights().bottomRows(1);
  small.texture_regressor =
      TextureRegressor(small_frame, intensities, weights, regressor.residual_variance(), regressor.training_fits());
  small.patches = first_scale(real.patches);
  small.profiles.positive_yaw = first_scale(real.profiles.positive_yaw);
  small.profiles.negative_yaw = first_scale(real.profiles.negative_yaw);
  small.initialiser = real.initialiser;
  StartRegressorStage stage = real.start_regressor.stages().front();
  const double to_small = static_cast<double>(kCrop) / stage.crop_size;
  stage.model_to_crop = SimilarityTransform{stage.model_to_crop.a * to_small, stage.model_to_crop.b * to_small,
                                            stage.model_to_crop.tx * to_small, stage.model_to_crop.ty * to_small};
  const int features = StartRegressor::feature_size(stage.kind, kCrop, shape.num_points());
  Eigen::MatrixXf stage_weights(features + 1, 4 + kModes);
  stage_weights << stage.weights.topLeftCorner(features, 4 + kModes), stage.weights.bottomLeftCorner(1, 4 + kModes);
  stage.crop_size = kCrop;
  stage.weights = stage_weights;
  small.start_regressor = StartRegressor(shape.num_points(), kModes, {stage});
  small.head_pose = real.head_pose;
  return small;
}

// The shipped prior cut to its first five blendshapes (each frame block of the means and
// covariances) and its first two components: a valid prior of some 4 KB.
AnimationPrior small_prior(const AnimationPrior& prior) {
  constexpr int kShapes = 5;
  const int m = prior.num_shapes(), blocks = prior.history() + 1;
  std::vector<Eigen::Index> kept;
  for (int block = 0; block < blocks; ++block)
    for (int j = 0; j < kShapes; ++j) kept.push_back(static_cast<Eigen::Index>(block * m + j));
  const int components = std::min(2, prior.num_components());
  std::vector<Eigen::VectorXd> means;
  std::vector<Eigen::MatrixXd> covariances;
  for (int k = 0; k < components; ++k) {
    means.push_back(prior.means()[k](kept));
    covariances.push_back(prior.covariances()[k](kept, kept));
  }
  Eigen::VectorXd weights = prior.weights().head(components);
  weights /= weights.sum();
  return AnimationPrior(std::vector<std::string>(prior.names().begin(), prior.names().begin() + kShapes),
                        prior.history(), weights, means, covariances, "the shipped prior, cut (fuzz seed)");
}

// The face model's small sections alone, the face model cut small, and the prior cut small.
void model_seeds(const fs::path& models, const fs::path& out) {
  const ModelFile face = ModelFile::load(models / "face68.ftm");
  for (const ModelSection& section : face.sections()) {
    const std::string name = tag_string(section.tag);
    // The sections that are small as shipped, alone (the large ones are in small.ftm, cut).
    if (section.payload.size() >= 64 * 1024) continue;
    spit(out / "fuzz_model_file" / (name + ".ftm"), container({&section}));
    spit(out / "fuzz_face_model" / (name + ".ftm"), container({&section}));
  }

  for (const char* harness : {"fuzz_face_model", "fuzz_model_file", "fuzz_animation_prior"})
    fs::create_directories(out / harness);
  const FaceModel small = small_face_model(FaceModel::load(models / "face68.ftm"));
  small.save(out / "fuzz_face_model" / "small.ftm");
  small.save(out / "fuzz_model_file" / "small.ftm");

  const AnimationPrior prior = AnimationPrior::read(ModelFile::load(models / "animation-prior.ftm"));
  ModelFile small_prior_file;
  small_prior(prior).write(small_prior_file);
  small_prior_file.save(out / "fuzz_animation_prior" / "small-prior.ftm");
  small_prior_file.save(out / "fuzz_model_file" / "small-prior.ftm");
}

// Ten labelled faces of the shared training set: their .pts files, and the CSVs our writers make
// of them.
void landmark_and_csv_seeds(const fs::path& shared, const fs::path& out, const std::vector<std::string>& names) {
  std::vector<ImageResult> results;
  TrackingCsv tracking;
  tracking.coefficient_names = {"jawOpen", "eyeBlinkLeft", "mouth,Smile \"quoted\""};
  for (std::size_t i = 0; i < names.size(); ++i) {
    const fs::path pts = shared / "data" / "300w-train" / (names[i] + ".pts");
    fs::create_directories(out / "fuzz_pts");
    fs::copy_file(pts, out / "fuzz_pts" / pts.filename(), fs::copy_options::overwrite_existing);
    const Shape2D shape = read_pts(pts);
    results.push_back({names[i] + ".jpg", i != 3, 0.5 + 0.01 * static_cast<double>(i), i != 3 ? shape : Shape2D()});
    FrameResult frame;
    frame.frame = static_cast<int>(i);
    frame.timestamp = static_cast<double>(i) / 30.0;
    frame.success = i != 3;
    frame.confidence = 0.9;
    if (frame.success) {
      frame.shape = shape;
      frame.rotation = Eigen::Vector3d(0.05, -0.1 * static_cast<double>(i), 0.02);
      frame.scale = 4.5;
      frame.translation = shape.colwise().mean().transpose();
      frame.coefficients = {0.1 * static_cast<double>(i), 0.0, 1.0};
    }
    tracking.frames.push_back(frame);
  }
  fs::create_directories(out / "fuzz_results_csv");
  write_image_results_csv(out / "fuzz_results_csv" / "results.csv", results);
  fs::create_directories(out / "fuzz_tracking_csv");
  write_tracking_csv(out / "fuzz_tracking_csv" / "tracking.csv", tracking);
  tracking.coefficient_names.clear();
  for (auto& frame : tracking.frames) frame.coefficients.clear();
  write_tracking_csv(out / "fuzz_tracking_csv" / "landmarks-only.csv", tracking);
}

// The ICT face cut to its first `keep` vertices (the triangles among them, every blendshape, the
// landmarks moved onto them), small enough to mutate quickly.
Avatar cut_avatar(const Avatar& ict, int keep) {
  std::vector<MeshTriangle> triangles;
  for (const MeshTriangle& t : ict.triangles())
    if (t[0] < keep && t[1] < keep && t[2] < keep) triangles.push_back(t);
  std::vector<Points3D> deltas;
  for (int j = 0; j < ict.num_blendshapes(); ++j) deltas.push_back(ict.delta(j).topRows(keep));
  std::vector<int> landmarks;
  for (int index : ict.landmark_indices()) landmarks.push_back(index % keep);
  return Avatar(ict.neutral().topRows(keep), deltas, ict.names(), triangles, landmarks, "ICT face, cut");
}

std::string obj_text(const Points3D& vertices, const std::vector<MeshTriangle>& triangles) {
  std::ostringstream out;
  out.imbue(std::locale::classic());
  for (Eigen::Index i = 0; i < vertices.rows(); ++i)
    out << "v " << vertices(i, 0) << " " << vertices(i, 1) << " " << vertices(i, 2) << "\n";
  for (const MeshTriangle& t : triangles) out << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
  return out.str();
}

void avatar_seeds(const fs::path& shared, const fs::path& out) {
  const fs::path ict_folder = shared / "avatars" / "ict-face";
  spit(out / "fuzz_landmark_indices" / "landmarks_ibug68.txt", slurp(ict_folder / "landmarks_ibug68.txt"));
  spit(out / "fuzz_landmark_indices" / "ibug68_mean_neutral.txt", slurp(ict_folder / "ibug68_mean_neutral.txt"));
  const Avatar ict = load_avatar(ict_folder / "ict-face.glb");
  const Avatar cut = cut_avatar(ict, 40);

  // OBJ folder: neutral, two blendshapes and the landmarks, one file after another.
  std::string folder = "#file neutral.obj\n" + obj_text(cut.neutral(), cut.triangles());
  for (const char* name : {"jawOpen", "eyeBlinkLeft"}) {
    const int j = cut.find(name);
    folder += std::string("#file ") + name + ".obj\n" + obj_text(cut.neutral() + cut.delta(j), {});
  }
  folder += "#file landmarks_ibug68.txt\n";
  for (int index : cut.landmark_indices()) folder += std::to_string(index) + "\n";
  spit(out / "fuzz_obj_avatar" / "ict-cut.txt", folder);
  std::string first_lines;
  std::istringstream neutral(slurp(ict_folder / "obj" / "neutral.obj"));
  for (std::string line; std::getline(neutral, line) && first_lines.size() < 4000;)
    if (line.rfind("v ", 0) == 0 || line.rfind("#", 0) == 0) first_lines += line + "\n";
  spit(out / "fuzz_obj_avatar" / "ict-neutral-start.obj", first_lines + "f 1 2 3 4\nf -1 -2 -3\n");

  // glTF: our writer's .glb of the cut face with a two-key animation, and the same as JSON
  // with the buffer embedded as a data uri.
  MorphAnimation animation;
  animation.names = cut.names();
  animation.times = {0.0, 0.5};
  animation.weights = Eigen::MatrixXd::Constant(2, cut.num_blendshapes(), 0.25);
  fs::create_directories(out / "fuzz_gltf_avatar");
  write_gltf_animation(out / "fuzz_gltf_avatar" / "ict-cut.glb", cut, animation);
  tinygltf::TinyGLTF gltf;
  tinygltf::Model model;
  std::string error, warning;
  if (!gltf.LoadBinaryFromFile(&model, &error, &warning, (out / "fuzz_gltf_avatar" / "ict-cut.glb").string()))
    throw Error("cannot read back the seed .glb: " + error);
  std::ostringstream json;
  gltf.WriteGltfSceneToStream(&model, json, false, false);
  spit(out / "fuzz_gltf_avatar" / "ict-cut.gltf", json.str());
  // The harness's buffer.bin (one triangle and one morph target) named by a .gltf.
  spit(out / "fuzz_gltf_avatar" / "triangle.gltf",
       R"({"asset":{"version":"2.0"},"buffers":[{"uri":"buffer.bin","byteLength":72}],)"
       R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":36}],)"
       R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"},)"
       R"({"bufferView":1,"componentType":5126,"count":3,"type":"VEC3"}],)"
       R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"targets":[{"POSITION":1}]}],)"
       R"("extras":{"targetNames":["a"]}}]})");
}

std::vector<std::string> first_names(const fs::path& list, std::size_t count) {
  std::vector<std::string> names;
  std::ifstream in(list);
  for (std::string name; names.size() < count && std::getline(in, name);)
    if (!name.empty()) names.push_back(name);
  return names;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: make_fuzz_seeds SHARED_DATA MODELS_FOLDER OUT_FOLDER\n");
    return 2;
  }
  const fs::path shared = argv[1], models = argv[2], out = argv[3];
  try {
    model_seeds(models, out);
    landmark_and_csv_seeds(shared, out, first_names(shared / "data" / "300w-train-fit.txt", 10));
    avatar_seeds(shared, out);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_fuzz_seeds: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
