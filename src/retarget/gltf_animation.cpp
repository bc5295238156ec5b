#include "facetrack/retarget/gltf_animation.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include "facetrack/core/error.hpp"
#include "facetrack/core/output_file.hpp"
#include "retarget/gltf_io.hpp"

namespace fs = std::filesystem;

namespace facetrack {

namespace {

// Appends `values` to the single buffer (4-byte aligned), with a view and an accessor.
int add_accessor(tinygltf::Model& model, const std::vector<float>& values, int type, std::size_t count, int target,
                 bool with_bounds, int components) {
  auto& data = model.buffers[0].data;
  while (data.size() % 4) data.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = data.size();
  view.byteLength = values.size() * sizeof(float);
  view.target = target;
  const auto* bytes = reinterpret_cast<const unsigned char*>(values.data());
  data.insert(data.end(), bytes, bytes + view.byteLength);
  model.bufferViews.push_back(view);

  tinygltf::Accessor accessor;
  accessor.bufferView = static_cast<int>(model.bufferViews.size()) - 1;
  accessor.byteOffset = 0;
  accessor.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  accessor.count = count;
  accessor.type = type;
  if (with_bounds) {
    // glTF requires min/max for POSITION and for animation inputs.
    accessor.minValues.assign(static_cast<std::size_t>(components), std::numeric_limits<double>::infinity());
    accessor.maxValues.assign(static_cast<std::size_t>(components), -std::numeric_limits<double>::infinity());
    for (std::size_t i = 0; i < count; ++i)
      for (int k = 0; k < components; ++k) {
        const double v = values[i * static_cast<std::size_t>(components) + static_cast<std::size_t>(k)];
        accessor.minValues[static_cast<std::size_t>(k)] = std::min(accessor.minValues[static_cast<std::size_t>(k)], v);
        accessor.maxValues[static_cast<std::size_t>(k)] = std::max(accessor.maxValues[static_cast<std::size_t>(k)], v);
      }
  }
  model.accessors.push_back(accessor);
  return static_cast<int>(model.accessors.size()) - 1;
}

}  // namespace

void write_gltf_animation(const fs::path& path, const Avatar& avatar, const MorphAnimation& animation) {
  const std::string name = path.string();
  const std::size_t frames = animation.times.size();
  const auto m = static_cast<std::size_t>(avatar.num_blendshapes());
  if (animation.names != avatar.names()) throw Error(name + ": the animation's blendshapes are not the avatar's");
  if (frames == 0) throw Error(name + ": no keyframes to write");
  if (animation.weights.rows() != static_cast<Eigen::Index>(frames) ||
      animation.weights.cols() != static_cast<Eigen::Index>(m))
    throw Error(name + ": keyframe weights are not frames x blendshapes");
  if (!animation.weights.allFinite()) throw Error(name + ": non-finite keyframe weights");
  for (std::size_t t = 0; t < frames; ++t) {
    if (!std::isfinite(animation.times[t]) || (t > 0 && !(animation.times[t] > animation.times[t - 1])))
      throw Error(name + ": keyframe times must be finite and strictly increasing (frame " + std::to_string(t) + ")");
  }

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "facetrack ft-retarget";
  model.buffers.resize(1);
  const auto v = static_cast<std::size_t>(avatar.num_vertices());

  std::vector<float> positions(3 * v), normals(3 * v, 0.0f);
  for (std::size_t i = 0; i < v; ++i)
    for (int k = 0; k < 3; ++k)
      positions[3 * i + k] = static_cast<float>(avatar.neutral()(static_cast<Eigen::Index>(i), k));
  Points3D vertex_normals = Points3D::Zero(avatar.num_vertices(), 3);
  std::vector<std::uint32_t> indices;
  for (const auto& t : avatar.triangles()) {
    const Eigen::RowVector3d face = (avatar.neutral().row(t[1]) - avatar.neutral().row(t[0]))
                                        .cross(avatar.neutral().row(t[2]) - avatar.neutral().row(t[0]));
    for (int i : t) {
      vertex_normals.row(i) += face;
      indices.push_back(static_cast<std::uint32_t>(i));
    }
  }
  for (std::size_t i = 0; i < v; ++i) {
    Eigen::RowVector3d n = vertex_normals.row(static_cast<Eigen::Index>(i));
    n = n.norm() > 0 ? (n / n.norm()).eval() : Eigen::RowVector3d(0, 0, 1);
    for (int k = 0; k < 3; ++k) normals[3 * i + k] = static_cast<float>(n(k));
  }

  tinygltf::Primitive primitive;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  primitive.attributes["POSITION"] =
      add_accessor(model, positions, TINYGLTF_TYPE_VEC3, v, TINYGLTF_TARGET_ARRAY_BUFFER, true, 3);
  primitive.attributes["NORMAL"] =
      add_accessor(model, normals, TINYGLTF_TYPE_VEC3, v, TINYGLTF_TARGET_ARRAY_BUFFER, false, 3);
  {
    auto& data = model.buffers[0].data;
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = data.size();
    view.byteLength = indices.size() * sizeof(std::uint32_t);
    view.target = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;
    const auto* bytes = reinterpret_cast<const unsigned char*>(indices.data());
    data.insert(data.end(), bytes, bytes + view.byteLength);
    model.bufferViews.push_back(view);
    tinygltf::Accessor accessor;
    accessor.bufferView = static_cast<int>(model.bufferViews.size()) - 1;
    accessor.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    accessor.count = indices.size();
    accessor.type = TINYGLTF_TYPE_SCALAR;
    model.accessors.push_back(accessor);
    primitive.indices = static_cast<int>(model.accessors.size()) - 1;
  }
  tinygltf::Value::Array target_names;
  for (std::size_t j = 0; j < m; ++j) {
    const Eigen::MatrixXd& deltas = avatar.delta_matrix();
    std::vector<float> delta(3 * v);
    for (std::size_t i = 0; i < 3 * v; ++i)
      delta[i] = static_cast<float>(deltas(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)));
    primitive.targets.push_back(
        {{"POSITION", add_accessor(model, delta, TINYGLTF_TYPE_VEC3, v, TINYGLTF_TARGET_ARRAY_BUFFER, true, 3)}});
    target_names.emplace_back(avatar.names()[j]);
  }

  tinygltf::Material material;
  material.name = "skin";
  material.pbrMetallicRoughness.baseColorFactor = {0.88, 0.75, 0.67, 1.0};
  material.pbrMetallicRoughness.metallicFactor = 0.0;
  material.pbrMetallicRoughness.roughnessFactor = 0.7;
  material.doubleSided = true;
  model.materials.push_back(material);
  primitive.material = 0;

  tinygltf::Mesh mesh;
  mesh.name = "avatar";
  mesh.primitives.push_back(primitive);
  mesh.weights.assign(m, 0.0);
  tinygltf::Value::Object extras;
  extras["targetNames"] = tinygltf::Value(target_names);
  mesh.extras = tinygltf::Value(extras);
  model.meshes.push_back(mesh);

  tinygltf::Node node;
  node.name = "avatar";
  node.mesh = 0;
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  model.scenes.push_back(scene);
  model.defaultScene = 0;

  std::vector<float> times(frames), weights(frames * m);
  for (std::size_t t = 0; t < frames; ++t) {
    times[t] = static_cast<float>(animation.times[t]);
    for (std::size_t j = 0; j < m; ++j)
      weights[t * m + j] =
          static_cast<float>(animation.weights(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(j)));
  }
  for (std::size_t t = 1; t < frames; ++t)
    if (!(times[t] > times[t - 1]))
      throw Error(name + ": keyframe times " + std::to_string(t - 1) + " and " + std::to_string(t) +
                  " are equal in single precision");
  tinygltf::AnimationSampler sampler;
  sampler.input = add_accessor(model, times, TINYGLTF_TYPE_SCALAR, frames, 0, true, 1);
  // The output holds frames x m scalars: one weight per morph target per keyframe.
  sampler.output = add_accessor(model, weights, TINYGLTF_TYPE_SCALAR, frames * m, 0, false, 1);
  sampler.interpolation = "LINEAR";
  tinygltf::AnimationChannel channel;
  channel.sampler = 0;
  channel.target_node = 0;
  channel.target_path = "weights";
  tinygltf::Animation anim;
  anim.name = "facetrack";
  anim.samplers.push_back(sampler);
  anim.channels.push_back(channel);
  model.animations.push_back(anim);

  tinygltf::TinyGLTF writer;
  std::ostringstream stream;
  if (!writer.WriteGltfSceneToStream(&model, stream, false, true)) throw Error(name + ": cannot encode the glTF file");
  write_file_atomically(path, stream.str());
}

MorphAnimation read_gltf_animation(const fs::path& path) {
  const std::string name = path.string();
  const tinygltf::Model model = gltf::load_model(name);
  for (const auto& animation : model.animations) {
    for (const auto& channel : animation.channels) {
      if (channel.target_path != "weights") continue;
      if (channel.sampler < 0 || channel.sampler >= static_cast<int>(animation.samplers.size()))
        throw Error(name + ": animation channel with a bad sampler");
      if (channel.target_node < 0 || channel.target_node >= static_cast<int>(model.nodes.size()))
        throw Error(name + ": animation channel with a bad target node");
      const tinygltf::Node& node = model.nodes[static_cast<std::size_t>(channel.target_node)];
      if (node.mesh < 0 || node.mesh >= static_cast<int>(model.meshes.size()))
        throw Error(name + ": the animated node has no mesh");
      const tinygltf::Mesh& mesh = model.meshes[static_cast<std::size_t>(node.mesh)];
      MorphAnimation result;
      if (mesh.extras.IsObject() && mesh.extras.Has("targetNames")) {
        const tinygltf::Value& list = mesh.extras.Get("targetNames");
        for (std::size_t j = 0; j < list.ArrayLen(); ++j)
          result.names.push_back(list.Get(static_cast<int>(j)).Get<std::string>());
      }
      const tinygltf::AnimationSampler& sampler = animation.samplers[static_cast<std::size_t>(channel.sampler)];
      const std::vector<double> times = gltf::read_accessor(model, sampler.input, 1, name + ": animation input");
      const std::vector<double> values = gltf::read_accessor(model, sampler.output, 1, name + ": animation output");
      if (times.empty() || values.size() % times.size() != 0)
        throw Error(name + ": animation output size is not a multiple of its keyframe count");
      const std::size_t m = values.size() / times.size();
      result.times = times;
      result.weights.resize(static_cast<Eigen::Index>(times.size()), static_cast<Eigen::Index>(m));
      for (std::size_t t = 0; t < times.size(); ++t)
        for (std::size_t j = 0; j < m; ++j)
          result.weights(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(j)) = values[t * m + j];
      return result;
    }
  }
  throw Error(name + ": no morph-target weight animation");
}

}  // namespace facetrack
