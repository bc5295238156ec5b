// --gltf on the user's own avatar, end to end (ft-track in one pass, ft-retarget from a CSV): the
// avatar's material, texture, node hierarchy, skin and extensions are kept, the animation adds a
// morph-weight channel and the head's rotation, and the Khronos glTF validator (npm
// gltf-validator, installed by the gltf_validator_setup test) reports no error. The avatar is the
// ICT face made into a skinned, textured character in a node hierarchy here.

#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <opencv2/imgcodecs.hpp>

#include "facetrack/core/tracking_csv.hpp"
#include "facetrack/retarget/gltf_animation.hpp"
#include "facetrack/retarget/sequence_timeline.hpp"
#include "run_tool.hpp"
#include "test_data.hpp"

using namespace facetrack;
using namespace facetrack::testing;
namespace fs = std::filesystem;

namespace {

int add_view(tinygltf::Model& model, const void* bytes, std::size_t size) {
  auto& data = model.buffers[0].data;
  while (data.size() % 4) data.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = data.size();
  view.byteLength = size;
  data.insert(data.end(), static_cast<const unsigned char*>(bytes), static_cast<const unsigned char*>(bytes) + size);
  model.bufferViews.push_back(view);
  return static_cast<int>(model.bufferViews.size()) - 1;
}

template <typename T>
int add_accessor(tinygltf::Model& model, const std::vector<T>& values, int component_type, int type,
                 std::size_t count) {
  tinygltf::Accessor accessor;
  accessor.bufferView = add_view(model, values.data(), values.size() * sizeof(T));
  accessor.componentType = component_type;
  accessor.type = type;
  accessor.count = count;
  model.accessors.push_back(accessor);
  return static_cast<int>(model.accessors.size()) - 1;
}

Eigen::Matrix4d trs(const Eigen::Vector3d& t, const Eigen::Quaterniond& r) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 3>(0, 0) = r.toRotationMatrix();
  m.block<3, 1>(0, 3) = t;
  return m;
}

void set_trs(tinygltf::Node& node, const Eigen::Vector3d& t, const Eigen::Quaterniond& r) {
  node.translation = {t.x(), t.y(), t.z()};
  node.rotation = {r.x(), r.y(), r.z(), r.w()};
}

// Avatar (root, turned) -> Neck -> Head, and the face mesh (skinned to Head, textured) beside them.
std::vector<unsigned char> make_character(const fs::path& ict, const fs::path& out) {
  tinygltf::TinyGLTF io;
  tinygltf::Model model;
  std::string error, warning;
  REQUIRE(io.LoadBinaryFromFile(&model, &error, &warning, ict.string()));
  tinygltf::Primitive& primitive = model.meshes[0].primitives[0];
  const std::size_t v = model.accessors[static_cast<std::size_t>(primitive.attributes.at("POSITION"))].count;
  std::vector<float> uv(2 * v, 0.5f), weights(4 * v, 0.0f);
  std::vector<std::uint16_t> joints(4 * v, 0);
  for (std::size_t i = 0; i < v; ++i) {
    uv[2 * i] = static_cast<float>(i % 7) / 7.0f;
    joints[4 * i] = 1;  // Head
    weights[4 * i] = 1.0f;
  }
  primitive.attributes["TEXCOORD_0"] = add_accessor(model, uv, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, v);
  primitive.attributes["JOINTS_0"] =
      add_accessor(model, joints, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_VEC4, v);
  primitive.attributes["WEIGHTS_0"] =
      add_accessor(model, weights, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, v);

  cv::Mat checker(8, 8, CV_8UC3, cv::Scalar(200, 170, 150));
  for (int y = 0; y < 8; ++y)
    for (int x = (y % 2); x < 8; x += 2) checker.at<cv::Vec3b>(y, x) = cv::Vec3b(90, 60, 40);
  std::vector<unsigned char> png;
  REQUIRE(cv::imencode(".png", checker, png));
  tinygltf::Image image;
  image.name = "skin-texture";
  image.mimeType = "image/png";
  image.bufferView = add_view(model, png.data(), png.size());
  model.images.push_back(image);
  model.samplers.push_back(tinygltf::Sampler());
  tinygltf::Texture texture;
  texture.source = 0;
  texture.sampler = 0;
  model.textures.push_back(texture);
  tinygltf::Material material;
  material.name = "skin";
  material.pbrMetallicRoughness.baseColorTexture.index = 0;
  material.emissiveFactor = {0.1, 0.0, 0.0};
  tinygltf::Value::Object strength;
  strength["emissiveStrength"] = tinygltf::Value(2.0);
  material.extensions["KHR_materials_emissive_strength"] = tinygltf::Value(strength);
  model.materials.push_back(material);
  model.extensionsUsed.push_back("KHR_materials_emissive_strength");
  primitive.material = 0;

  const Eigen::Quaterniond turned(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()));
  const Eigen::Quaterniond tilted(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()));
  tinygltf::Node root, neck, head;
  root.name = "Avatar";
  neck.name = "Neck";
  head.name = "Head";
  set_trs(root, {0, 100, 0}, turned);
  set_trs(neck, {0, -8, -2}, tilted);
  set_trs(head, {0, 6, 1}, Eigen::Quaterniond::Identity());
  model.nodes[0].skin = 0;
  root.children = {2};  // the skinned face is a root node of its own: glTF ignores its transform
  neck.children = {3};
  model.nodes.push_back(root);  // 1
  model.nodes.push_back(neck);  // 2
  model.nodes.push_back(head);  // 3
  const Eigen::Matrix4d root_world = trs({0, 100, 0}, turned);
  const Eigen::Matrix4d neck_world = root_world * trs({0, -8, -2}, tilted);
  const Eigen::Matrix4d head_world = neck_world * trs({0, 6, 1}, Eigen::Quaterniond::Identity());
  std::vector<float> inverse_binds;
  for (const Eigen::Matrix4d& world : {neck_world, head_world}) {
    const Eigen::Matrix4d inverse = world.inverse();
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) inverse_binds.push_back(static_cast<float>(inverse(r, c)));
  }
  tinygltf::Skin skin;
  skin.name = "rig";
  skin.joints = {2, 3};
  skin.inverseBindMatrices = add_accessor(model, inverse_binds, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_MAT4, 2);
  model.skins.push_back(skin);
  model.scenes[0].nodes = {1, 0};
  REQUIRE(io.WriteGltfSceneToFile(&model, out.string(), true, true, false, true));
  for (const char* file : {"landmarks_ibug68.txt", "ibug68_mean_neutral.txt", "ibug68_identity_basis.txt"})
    fs::create_symlink(ict.parent_path() / file, out.parent_path() / file);
  return png;
}

int node_named(const tinygltf::Model& model, const std::string& name) {
  for (std::size_t n = 0; n < model.nodes.size(); ++n)
    if (model.nodes[n].name == name) return static_cast<int>(n);
  return -1;
}

// The character came through whole, with the animation on the face and the head.
void check_kept(const fs::path& glb, const std::vector<unsigned char>& png) {
  tinygltf::TinyGLTF io;
  tinygltf::Model model;
  std::string error, warning;
  REQUIRE(io.LoadBinaryFromFile(&model, &error, &warning, glb.string()));
  REQUIRE(model.materials.size() == 1);
  CHECK(model.materials[0].name == "skin");
  CHECK(model.materials[0].pbrMetallicRoughness.baseColorTexture.index == 0);
  CHECK(model.materials[0].extensions.count("KHR_materials_emissive_strength") == 1);
  CHECK(model.extensionsUsed == std::vector<std::string>{"KHR_materials_emissive_strength"});
  REQUIRE(model.images.size() == 1);
  const auto& view = model.bufferViews[static_cast<std::size_t>(model.images[0].bufferView)];
  const auto& data = model.buffers[static_cast<std::size_t>(view.buffer)].data;
  CHECK(std::vector<unsigned char>(data.begin() + static_cast<long>(view.byteOffset),
                                   data.begin() + static_cast<long>(view.byteOffset + view.byteLength)) == png);
  REQUIRE(model.skins.size() == 1);
  CHECK(model.skins[0].joints.size() == 2);
  const int root = node_named(model, "Avatar"), head = node_named(model, "Head"), face = node_named(model, "ict_face");
  REQUIRE(root >= 0);
  REQUIRE(head >= 0);
  REQUIRE(face >= 0);
  CHECK(model.nodes[static_cast<std::size_t>(root)].children.size() == 1);
  CHECK(model.scenes[0].nodes == std::vector<int>{root, face});
  REQUIRE(model.animations.size() == 1);
  const tinygltf::Animation& animation = model.animations[0];
  CHECK(animation.name == "facetrack");
  bool weights = false, rotation = false;
  for (const auto& channel : animation.channels) {
    weights = weights || (channel.target_path == "weights" && channel.target_node == face);
    rotation = rotation || (channel.target_path == "rotation" && channel.target_node == head);
  }
  CHECK(weights);
  CHECK(rotation);
}

// The Khronos validator's verdict: true when it ran and found no error; skips (WARN) without it.
bool validator_accepts(const fs::path& glb) {
  const fs::path installed = fs::path(FACETRACK_GLTF_VALIDATOR_DIR) / "node_modules" / "gltf-validator";
  if (std::system("node --version >/dev/null 2>&1") != 0 || !fs::exists(installed)) {
    WARN("skipped the Khronos glTF validator: node or the npm package gltf-validator is not available ("
         << installed.string() << ")");
    return true;
  }
  const ToolRun r = run_shell("node " + std::string(FACETRACK_VALIDATE_SCRIPT) + " " + FACETRACK_GLTF_VALIDATOR_DIR +
                              " " + glb.string());
  INFO(r.output);
  CHECK_THAT(r.output, Catch::Contains("errors 0 warnings 0"));
  return r.exit_code == 0;
}

// The head rotations read back are the CSV's poses of the keyframes.
void check_rotations(const fs::path& glb, const TrackingCsv& csv) {
  const MorphAnimation animation = read_gltf_animation(glb);
  const MorphAnimation expected = keyframe_animation(csv.frames, csv.coefficient_names);
  REQUIRE(animation.times.size() == expected.times.size());
  REQUIRE(animation.head_rotations.size() == expected.times.size());
  double worst = 0, weights = 0;
  for (std::size_t t = 0; t < expected.times.size(); ++t)
    worst = std::max(worst, (animation.head_rotations[t] - expected.head_rotations[t]).cwiseAbs().maxCoeff());
  weights = (animation.weights - expected.weights).cwiseAbs().maxCoeff();
  CHECK(worst < 1e-4);
  CHECK(weights < 1e-6);
}

}  // namespace

TEST_CASE("--gltf keeps the user's character whole, adds weights and the head's rotation, and validates", "[shared]") {
  FACETRACK_REQUIRE_SHARED(demo, "video/talking-face.mp4");
  FACETRACK_REQUIRE_SHARED(ict, "avatars/ict-face/ict-face.glb");
  TempDir dir;
  const std::vector<unsigned char> png = make_character(ict, dir / "character.glb");
  const std::string landmarks = (ict.parent_path() / "ibug68_mean_neutral.txt").string();

  // ft-track, one pass.
  const ToolRun track = run_tool("ft-track --video " + demo.string() + " --max-frames 40 --landmarks-3d " + landmarks +
                                 " --avatar " + (dir / "character.glb").string() + " --csv " +
                                 (dir / "c.csv").string() + " --gltf " + (dir / "track.glb").string());
  INFO(track.output);
  REQUIRE(track.exit_code == 0);
  check_kept(dir / "track.glb", png);
  CHECK(validator_accepts(dir / "track.glb"));
  check_rotations(dir / "track.glb", read_tracking_csv(dir / "c.csv"));

  // ft-retarget from the tracking CSV.
  const ToolRun retarget =
      run_tool("ft-retarget --landmarks " + (dir / "c.csv").string() + " --avatar " + (dir / "character.glb").string() +
               " --csv " + (dir / "r.csv").string() + " --gltf " + (dir / "retarget.glb").string());
  INFO(retarget.output);
  REQUIRE(retarget.exit_code == 0);
  check_kept(dir / "retarget.glb", png);
  CHECK(validator_accepts(dir / "retarget.glb"));
  check_rotations(dir / "retarget.glb", read_tracking_csv(dir / "r.csv"));

  // The bare ICT face (no head node): the rotation goes on the mesh's node, and it validates too.
  const ToolRun bare = run_tool("ft-retarget --landmarks " + (dir / "c.csv").string() + " --avatar " + ict.string() +
                                " --gltf " + (dir / "ict.glb").string() + " --csv " + (dir / "ict.csv").string());
  INFO(bare.output);
  REQUIRE(bare.exit_code == 0);
  CHECK(validator_accepts(dir / "ict.glb"));
  check_rotations(dir / "ict.glb", read_tracking_csv(dir / "ict.csv"));

  // A head node that is not there is one clear error.
  const ToolRun missing =
      run_tool("ft-retarget --landmarks " + (dir / "c.csv").string() + " --avatar " + (dir / "character.glb").string() +
               " --gltf " + (dir / "x.glb").string() + " --gltf-head-node Skull");
  CHECK(missing.exit_code == 1);
  CHECK_THAT(missing.output, Catch::Contains("no node named 'Skull'"));
  CHECK_FALSE(fs::exists(dir / "x.glb"));
}
