// The animated glTF: the user's avatar file kept whole with a "facetrack" animation added
// (gltf_animation.hpp), or, for an avatar without a glTF file, its mesh written from scratch.

#include "facetrack/retarget/gltf_animation.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "facetrack/core/error.hpp"
#include "facetrack/core/geometry3d.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/core/output_file.hpp"
#include "retarget/gltf_io.hpp"

namespace fs = std::filesystem;

namespace facetrack {

namespace {

constexpr const char* kAnimationName = "facetrack";

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

// ---------------------------------------------------------------------------------------------
// Buffers, views and accessors

// Appends raw bytes to the (single) buffer, 4-byte aligned, as a new view; returns the view.
int add_view(tinygltf::Model& model, const void* bytes, std::size_t size, int target) {
  if (model.buffers.empty()) model.buffers.resize(1);
  auto& data = model.buffers[0].data;
  while (data.size() % 4) data.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = data.size();
  view.byteLength = size;
  view.target = target;
  const auto* begin = static_cast<const unsigned char*>(bytes);
  data.insert(data.end(), begin, begin + size);
  model.bufferViews.push_back(view);
  return static_cast<int>(model.bufferViews.size()) - 1;
}

// A float accessor over `values` (count elements of `components`), with min/max when asked
// (glTF requires them for POSITION and animation inputs).
int add_float_accessor(tinygltf::Model& model, const std::vector<float>& values, int type, int components,
                       int target = 0, bool with_bounds = false) {
  tinygltf::Accessor accessor;
  accessor.bufferView = add_view(model, values.data(), values.size() * sizeof(float), target);
  accessor.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  accessor.count = values.size() / static_cast<std::size_t>(components);
  accessor.type = type;
  if (with_bounds) {
    accessor.minValues.assign(static_cast<std::size_t>(components), std::numeric_limits<double>::infinity());
    accessor.maxValues.assign(static_cast<std::size_t>(components), -std::numeric_limits<double>::infinity());
    for (std::size_t i = 0; i < values.size(); ++i) {
      const std::size_t k = i % static_cast<std::size_t>(components);
      accessor.minValues[k] = std::min(accessor.minValues[k], static_cast<double>(values[i]));
      accessor.maxValues[k] = std::max(accessor.maxValues[k], static_cast<double>(values[i]));
    }
  }
  model.accessors.push_back(accessor);
  return static_cast<int>(model.accessors.size()) - 1;
}

// One buffer for everything (a .glb has one binary chunk): the others appended to the first,
// their views moved along.
void merge_buffers(tinygltf::Model& model) {
  if (model.buffers.empty()) return;
  std::vector<std::size_t> offsets(model.buffers.size(), 0);
  std::vector<unsigned char> merged = std::move(model.buffers[0].data);
  for (std::size_t b = 1; b < model.buffers.size(); ++b) {
    while (merged.size() % 4) merged.push_back(0);
    offsets[b] = merged.size();
    merged.insert(merged.end(), model.buffers[b].data.begin(), model.buffers[b].data.end());
  }
  for (auto& view : model.bufferViews) {
    const auto b = static_cast<std::size_t>(view.buffer);
    if (view.buffer < 0 || b >= offsets.size()) throw Error("a bufferView names buffer " + std::to_string(view.buffer));
    view.byteOffset += offsets[b];
    view.buffer = 0;
  }
  tinygltf::Buffer buffer = model.buffers[0];
  buffer.data = std::move(merged);
  buffer.uri.clear();
  model.buffers.assign(1, buffer);
}

std::string mime_type_of(const tinygltf::Image& image) {
  if (!image.mimeType.empty()) return image.mimeType;
  const std::string extension = lower(fs::path(image.uri).extension().string());
  if (extension == ".png") return "image/png";
  if (extension == ".jpg" || extension == ".jpeg") return "image/jpeg";
  if (extension == ".webp") return "image/webp";
  if (extension == ".ktx2") return "image/ktx2";
  return "application/octet-stream";
}

// Every image in the binary buffer, with its bytes as they were (load_model kept them undecoded).
void embed_images(tinygltf::Model& model, const std::string& source) {
  for (std::size_t i = 0; i < model.images.size(); ++i) {
    tinygltf::Image& image = model.images[i];
    if (image.bufferView < 0) {
      if (image.image.empty())
        throw Error(source + ": image " + std::to_string(i) + " ('" + image.uri + "') cannot be read");
      image.mimeType = mime_type_of(image);
      image.bufferView = add_view(model, image.image.data(), image.image.size(), 0);
      image.uri.clear();
    }
    image.image.clear();
    image.as_is = false;
  }
}

// ---------------------------------------------------------------------------------------------
// Nodes and their rotations

Eigen::Quaterniond node_rest_rotation(const tinygltf::Node& node) {
  if (node.rotation.size() == 4)
    return Eigen::Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]).normalized();
  if (node.matrix.size() == 16) {
    Eigen::Matrix3d m;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) m(r, c) = node.matrix[static_cast<std::size_t>(4 * c + r)];  // column-major
    for (int c = 0; c < 3; ++c) m.col(c).normalize();
    return Eigen::Quaterniond(m).normalized();
  }
  return Eigen::Quaterniond::Identity();
}

// An animated node must use TRS, not a matrix: the matrix (without shear) is split into them.
void use_trs(tinygltf::Node& node) {
  if (node.matrix.size() != 16) return;
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = node.matrix[static_cast<std::size_t>(4 * c + r)];
  const Eigen::Quaterniond q = node_rest_rotation(node);
  node.translation = {m(0, 3), m(1, 3), m(2, 3)};
  node.scale = {m.block<3, 1>(0, 0).norm(), m.block<3, 1>(0, 1).norm(), m.block<3, 1>(0, 2).norm()};
  node.rotation = {q.x(), q.y(), q.z(), q.w()};
  node.matrix.clear();
}

std::vector<int> parents_of(const tinygltf::Model& model) {
  std::vector<int> parent(model.nodes.size(), -1);
  for (std::size_t n = 0; n < model.nodes.size(); ++n)
    for (int child : model.nodes[n].children)
      if (child >= 0 && static_cast<std::size_t>(child) < parent.size())
        parent[static_cast<std::size_t>(child)] = static_cast<int>(n);
  return parent;
}

// The rotation of a node's frame in the scene (its own rotation included).
Eigen::Quaterniond world_rotation(const tinygltf::Model& model, const std::vector<int>& parent, int node) {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  for (int n = node, steps = 0; n >= 0 && steps <= static_cast<int>(parent.size());
       n = parent[static_cast<std::size_t>(n)], ++steps)
    q = node_rest_rotation(model.nodes[static_cast<std::size_t>(n)]) * q;
  return q;
}

// How the head node's local rotation follows a head rotation M given in the morph mesh's axes:
// local = P^-1 (A M A^-1) P R0, with P the head's parent frame, R0 its rest rotation and A the
// mesh's frame (identity for a skinned mesh, whose node transform glTF ignores).
struct HeadFrame {
  Eigen::Quaterniond parent, rest, mesh;

  Eigen::Quaterniond local(const Eigen::Quaterniond& m) const {
    return (parent.inverse() * mesh * m * mesh.inverse() * parent * rest).normalized();
  }
  Eigen::Quaterniond mesh_rotation(const Eigen::Quaterniond& local_rotation) const {
    return (mesh.inverse() * parent * local_rotation * rest.inverse() * parent.inverse() * mesh).normalized();
  }
};

HeadFrame head_frame(const tinygltf::Model& model, int head, int mesh_node) {
  const std::vector<int> parent = parents_of(model);
  HeadFrame frame;
  const int up = parent[static_cast<std::size_t>(head)];
  frame.parent = up >= 0 ? world_rotation(model, parent, up) : Eigen::Quaterniond::Identity();
  frame.rest = node_rest_rotation(model.nodes[static_cast<std::size_t>(head)]);
  frame.mesh = model.nodes[static_cast<std::size_t>(mesh_node)].skin >= 0 ? Eigen::Quaterniond::Identity()
                                                                          : world_rotation(model, parent, mesh_node);
  return frame;
}

// Tracking-CSV angles (camera axes) <-> the rotation in the mesh's (avatar) axes: M = F R F.
const Eigen::Matrix3d& flip() {
  static const Eigen::Matrix3d f = Eigen::Vector3d(1, -1, -1).asDiagonal();
  return f;
}
Eigen::Quaterniond mesh_axes_rotation(const Eigen::Vector3d& camera_rotation) {
  return Eigen::Quaterniond(Eigen::Matrix3d(flip() * euler_to_matrix(camera_rotation) * flip())).normalized();
}
Eigen::Vector3d camera_angles(const Eigen::Quaterniond& mesh_rotation) {
  return matrix_to_euler(flip() * mesh_rotation.toRotationMatrix() * flip());
}

// ---------------------------------------------------------------------------------------------
// Finding the morph mesh and the head

int morph_mesh(const tinygltf::Model& model) {
  for (std::size_t m = 0; m < model.meshes.size(); ++m) {
    const auto& primitives = model.meshes[m].primitives;
    if (!primitives.empty() && !primitives[0].targets.empty()) return static_cast<int>(m);
  }
  return model.meshes.empty() ? -1 : 0;
}

std::vector<std::string> target_names(const tinygltf::Mesh& mesh) {
  std::vector<std::string> names;
  if (!mesh.extras.IsObject() || !mesh.extras.Has("targetNames")) return names;
  const tinygltf::Value& list = mesh.extras.Get("targetNames");
  for (std::size_t j = 0; j < list.ArrayLen(); ++j) {
    const tinygltf::Value& entry = list.Get(static_cast<int>(j));
    names.push_back(entry.IsString() ? entry.Get<std::string>() : std::string());
  }
  return names;
}

std::vector<int> nodes_showing(const tinygltf::Model& model, int mesh) {
  std::vector<int> nodes;
  for (std::size_t n = 0; n < model.nodes.size(); ++n)
    if (model.nodes[n].mesh == mesh) nodes.push_back(static_cast<int>(n));
  return nodes;
}

// The head bone of a VRM humanoid: VRM 0.x lists {bone, node} pairs, VRMC_vrm 1.0 maps names.
int vrm_head(const tinygltf::Model& model) {
  const auto vrm0 = model.extensions.find("VRM");
  if (vrm0 != model.extensions.end() && vrm0->second.Has("humanoid")) {
    const tinygltf::Value& bones = vrm0->second.Get("humanoid").Get("humanBones");
    for (std::size_t i = 0; i < bones.ArrayLen(); ++i) {
      const tinygltf::Value& bone = bones.Get(static_cast<int>(i));
      if (bone.Get("bone").IsString() && bone.Get("bone").Get<std::string>() == "head" && bone.Get("node").IsInt())
        return bone.Get("node").Get<int>();
    }
  }
  const auto vrm1 = model.extensions.find("VRMC_vrm");
  if (vrm1 != model.extensions.end() && vrm1->second.Has("humanoid")) {
    const tinygltf::Value& head = vrm1->second.Get("humanoid").Get("humanBones").Get("head");
    if (head.Get("node").IsInt()) return head.Get("node").Get<int>();
  }
  return -1;
}

int find_head_node(const tinygltf::Model& model, const std::string& wanted, int mesh_node, const std::string& source) {
  const auto named = [&](auto&& matches) {
    for (std::size_t n = 0; n < model.nodes.size(); ++n)
      if (matches(model.nodes[n].name)) return static_cast<int>(n);
    return -1;
  };
  if (!wanted.empty()) {
    const int node = named([&](const std::string& name) { return name == wanted; });
    if (node < 0) throw Error(source + ": no node named '" + wanted + "' for the head rotation");
    return node;
  }
  const int vrm = vrm_head(model);
  if (vrm >= 0 && static_cast<std::size_t>(vrm) < model.nodes.size()) return vrm;
  std::vector<bool> joint(model.nodes.size(), false);
  for (const auto& skin : model.skins)
    for (int j : skin.joints)
      if (j >= 0 && static_cast<std::size_t>(j) < joint.size()) joint[static_cast<std::size_t>(j)] = true;
  const auto ends_in_head = [](const std::string& name) {
    const std::string l = lower(name);
    return l.size() >= 4 && l.compare(l.size() - 4, 4, "head") == 0;
  };
  for (auto test : {+[](const std::string& l) { return l == "head"; }, +[](const std::string&) { return true; }})
    for (std::size_t n = 0; n < model.nodes.size(); ++n)
      if (joint[n] && ends_in_head(model.nodes[n].name) && test(lower(model.nodes[n].name))) return static_cast<int>(n);
  const int plain = named([](const std::string& name) { return lower(name) == "head"; });
  return plain >= 0 ? plain : mesh_node;
}

// ---------------------------------------------------------------------------------------------
// The animation

void check_animation(const std::string& name, const Avatar& avatar, const MorphAnimation& animation) {
  const std::size_t frames = animation.times.size();
  if (animation.names != avatar.names()) throw Error(name + ": the animation's blendshapes are not the avatar's");
  if (frames == 0) throw Error(name + ": no keyframes to write");
  if (animation.weights.rows() != static_cast<Eigen::Index>(frames) ||
      animation.weights.cols() != static_cast<Eigen::Index>(avatar.num_blendshapes()))
    throw Error(name + ": keyframe weights are not frames x blendshapes");
  if (!animation.weights.allFinite()) throw Error(name + ": non-finite keyframe weights");
  if (!animation.head_rotations.empty() && animation.head_rotations.size() != frames)
    throw Error(name + ": " + std::to_string(animation.head_rotations.size()) + " head rotations for " +
                std::to_string(frames) + " keyframes");
  for (const auto& r : animation.head_rotations)
    if (!r.allFinite()) throw Error(name + ": non-finite head rotation");
  for (std::size_t t = 0; t < frames; ++t) {
    const auto single = static_cast<float>(animation.times[t]);
    if (!std::isfinite(animation.times[t]) || animation.times[t] < 0 ||
        (t > 0 && !(single > static_cast<float>(animation.times[t - 1]))))
      throw Error(name + ": keyframe times must be finite, >= 0 and strictly increasing in single precision (frame " +
                  std::to_string(t) + ")");
  }
}

// Adds the "facetrack" animation (replacing one of that name): weights on every node that shows
// `mesh`, and the head rotation on `head` (when the animation has rotations).
void add_animation(tinygltf::Model& model, const MorphAnimation& animation, int mesh, int head) {
  model.animations.erase(std::remove_if(model.animations.begin(), model.animations.end(),
                                        [](const tinygltf::Animation& a) { return a.name == kAnimationName; }),
                         model.animations.end());
  const std::size_t frames = animation.times.size(), m = static_cast<std::size_t>(animation.weights.cols());
  std::vector<float> times(frames), weights(frames * m);
  for (std::size_t t = 0; t < frames; ++t) {
    times[t] = static_cast<float>(animation.times[t]);
    for (std::size_t j = 0; j < m; ++j)
      weights[t * m + j] =
          static_cast<float>(animation.weights(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(j)));
  }
  tinygltf::Animation result;
  result.name = kAnimationName;
  const int input = add_float_accessor(model, times, TINYGLTF_TYPE_SCALAR, 1, 0, true);
  const auto add_channel = [&](int output, int node, const char* path) {
    tinygltf::AnimationSampler sampler;
    sampler.input = input;
    sampler.output = output;
    sampler.interpolation = "LINEAR";
    result.samplers.push_back(sampler);
    tinygltf::AnimationChannel channel;
    channel.sampler = static_cast<int>(result.samplers.size()) - 1;
    channel.target_node = node;
    channel.target_path = path;
    result.channels.push_back(channel);
  };
  // The weights output holds frames x m scalars: one per morph target per keyframe.
  const int weight_output = add_float_accessor(model, weights, TINYGLTF_TYPE_SCALAR, 1);
  for (int node : nodes_showing(model, mesh)) add_channel(weight_output, node, "weights");
  if (!animation.head_rotations.empty()) {
    use_trs(model.nodes[static_cast<std::size_t>(head)]);
    const HeadFrame frame = head_frame(model, head, nodes_showing(model, mesh).front());
    std::vector<float> rotations;
    rotations.reserve(4 * frames);
    for (const auto& angles : animation.head_rotations) {
      const Eigen::Quaterniond q = frame.local(mesh_axes_rotation(angles));
      for (double c : {q.x(), q.y(), q.z(), q.w()}) rotations.push_back(static_cast<float>(c));
    }
    add_channel(add_float_accessor(model, rotations, TINYGLTF_TYPE_VEC4, 4), head, "rotation");
  }
  model.animations.push_back(result);
}

void write_model(const tinygltf::Model& model, const fs::path& path) {
  tinygltf::TinyGLTF writer;
  std::ostringstream stream;
  const bool binary = lower(path.extension().string()) != ".gltf";
  if (!writer.WriteGltfSceneToStream(&model, stream, !binary, binary))
    throw Error(path.string() + ": cannot encode the glTF file");
  write_file_atomically(path, stream.str());
}

// ---------------------------------------------------------------------------------------------
// An avatar without a glTF file: its mesh, normals and morph targets under one node.

int add_mesh_primitive(tinygltf::Model& model, const Avatar& avatar) {
  const auto v = static_cast<std::size_t>(avatar.num_vertices());
  std::vector<float> positions(3 * v), normals(3 * v, 0.0f);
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
    for (int k = 0; k < 3; ++k) {
      positions[3 * i + static_cast<std::size_t>(k)] =
          static_cast<float>(avatar.neutral()(static_cast<Eigen::Index>(i), k));
      normals[3 * i + static_cast<std::size_t>(k)] = static_cast<float>(n(k));
    }
  }
  tinygltf::Mesh mesh;
  mesh.name = "avatar";
  tinygltf::Primitive primitive;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  primitive.attributes["POSITION"] =
      add_float_accessor(model, positions, TINYGLTF_TYPE_VEC3, 3, TINYGLTF_TARGET_ARRAY_BUFFER, true);
  primitive.attributes["NORMAL"] =
      add_float_accessor(model, normals, TINYGLTF_TYPE_VEC3, 3, TINYGLTF_TARGET_ARRAY_BUFFER);
  tinygltf::Accessor index_accessor;
  index_accessor.bufferView =
      add_view(model, indices.data(), indices.size() * sizeof(std::uint32_t), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  index_accessor.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
  index_accessor.count = indices.size();
  index_accessor.type = TINYGLTF_TYPE_SCALAR;
  model.accessors.push_back(index_accessor);
  primitive.indices = static_cast<int>(model.accessors.size()) - 1;
  tinygltf::Value::Array names;
  const Eigen::MatrixXd& deltas = avatar.delta_matrix();
  for (int j = 0; j < avatar.num_blendshapes(); ++j) {
    std::vector<float> delta(3 * v);
    for (std::size_t i = 0; i < 3 * v; ++i) delta[i] = static_cast<float>(deltas(static_cast<Eigen::Index>(i), j));
    primitive.targets.push_back(
        {{"POSITION", add_float_accessor(model, delta, TINYGLTF_TYPE_VEC3, 3, TINYGLTF_TARGET_ARRAY_BUFFER, true)}});
    names.emplace_back(avatar.names()[static_cast<std::size_t>(j)]);
  }
  primitive.material = 0;
  mesh.primitives.push_back(primitive);
  mesh.weights.assign(static_cast<std::size_t>(avatar.num_blendshapes()), 0.0);
  tinygltf::Value::Object extras;
  extras["targetNames"] = tinygltf::Value(names);
  mesh.extras = tinygltf::Value(extras);
  model.meshes.push_back(mesh);
  return static_cast<int>(model.meshes.size()) - 1;
}

tinygltf::Model mesh_model(const Avatar& avatar) {
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "facetrack";
  model.buffers.resize(1);
  tinygltf::Material material;
  material.name = "skin";
  material.pbrMetallicRoughness.baseColorFactor = {0.88, 0.75, 0.67, 1.0};
  material.pbrMetallicRoughness.metallicFactor = 0.0;
  material.pbrMetallicRoughness.roughnessFactor = 0.7;
  material.doubleSided = true;
  model.materials.push_back(material);
  tinygltf::Node node;
  node.name = "avatar";
  node.mesh = add_mesh_primitive(model, avatar);
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  model.scenes.push_back(scene);
  model.defaultScene = 0;
  return model;
}

// The user's file, ready to take the animation: its morph mesh checked against the animation.
tinygltf::Model avatar_model(const fs::path& file, const MorphAnimation& animation, int& mesh) {
  const std::string source = file.string();
  tinygltf::Model model = gltf::load_model(source, true);
  mesh = morph_mesh(model);
  if (mesh < 0) throw Error(source + ": the glTF file has no mesh");
  if (target_names(model.meshes[static_cast<std::size_t>(mesh)]) != animation.names)
    throw Error(source + ": its morph targets are not the animation's blendshapes (was the avatar file changed?)");
  if (nodes_showing(model, mesh).empty()) throw Error(source + ": no node shows the mesh with the morph targets");
  try {
    merge_buffers(model);
  } catch (const Error& e) {
    throw Error(source + ": " + e.what());
  }
  embed_images(model, source);
  return model;
}

}  // namespace

void write_gltf_animation(const fs::path& path, const Avatar& avatar, const MorphAnimation& animation,
                          const GltfExportOptions& options) {
  check_animation(path.string(), avatar, animation);
  int mesh = 0;
  tinygltf::Model model =
      options.avatar_file.empty() ? mesh_model(avatar) : avatar_model(options.avatar_file, animation, mesh);
  const int mesh_node = nodes_showing(model, mesh).front();
  const int head = find_head_node(model, options.head_node, mesh_node,
                                  options.avatar_file.empty() ? path.string() : options.avatar_file.string());
  add_animation(model, animation, mesh, head);
  write_model(model, path);
}

namespace {

const tinygltf::Animation* chosen_animation(const tinygltf::Model& model) {
  for (const auto& animation : model.animations)
    if (animation.name == kAnimationName) return &animation;
  for (const auto& animation : model.animations)
    for (const auto& channel : animation.channels)
      if (channel.target_path == "weights") return &animation;
  return nullptr;
}

const tinygltf::AnimationSampler& sampler_of(const tinygltf::Animation& animation,
                                             const tinygltf::AnimationChannel& channel, const tinygltf::Model& model,
                                             const std::string& name) {
  if (channel.sampler < 0 || channel.sampler >= static_cast<int>(animation.samplers.size()))
    throw Error(name + ": animation channel with a bad sampler");
  if (channel.target_node < 0 || channel.target_node >= static_cast<int>(model.nodes.size()))
    throw Error(name + ": animation channel with a bad target node");
  return animation.samplers[static_cast<std::size_t>(channel.sampler)];
}

void read_head_rotations(const tinygltf::Model& model, const tinygltf::Animation& animation, int mesh_node,
                         const std::string& name, MorphAnimation& result) {
  for (const auto& channel : animation.channels) {
    if (channel.target_path != "rotation") continue;
    const auto& sampler = sampler_of(animation, channel, model, name);
    const std::vector<double> values = gltf::read_accessor(model, sampler.output, 4, name + ": rotation output");
    if (values.size() != 4 * result.times.size())
      throw Error(name + ": the rotation channel's keyframes are not the weights'");
    const HeadFrame frame = head_frame(model, channel.target_node, mesh_node);
    for (std::size_t t = 0; t < result.times.size(); ++t) {
      const Eigen::Quaterniond local(values[4 * t + 3], values[4 * t], values[4 * t + 1], values[4 * t + 2]);
      result.head_rotations.push_back(camera_angles(frame.mesh_rotation(local.normalized())));
    }
    return;
  }
}

}  // namespace

MorphAnimation read_gltf_animation(const fs::path& path) {
  const std::string name = path.string();
  const tinygltf::Model model = gltf::load_model(name, true);
  const tinygltf::Animation* animation = chosen_animation(model);
  if (!animation) throw Error(name + ": no morph-target weight animation");
  for (const auto& channel : animation->channels) {
    if (channel.target_path != "weights") continue;
    const auto& sampler = sampler_of(*animation, channel, model, name);
    const tinygltf::Node& node = model.nodes[static_cast<std::size_t>(channel.target_node)];
    if (node.mesh < 0 || node.mesh >= static_cast<int>(model.meshes.size()))
      throw Error(name + ": the animated node has no mesh");
    MorphAnimation result;
    result.names = target_names(model.meshes[static_cast<std::size_t>(node.mesh)]);
    result.times = gltf::read_accessor(model, sampler.input, 1, name + ": animation input");
    const std::vector<double> values = gltf::read_accessor(model, sampler.output, 1, name + ": animation output");
    if (result.times.empty() || values.size() % result.times.size() != 0)
      throw Error(name + ": animation output size is not a multiple of its keyframe count");
    const std::size_t m = values.size() / result.times.size();
    result.weights.resize(static_cast<Eigen::Index>(result.times.size()), static_cast<Eigen::Index>(m));
    for (std::size_t t = 0; t < result.times.size(); ++t)
      for (std::size_t j = 0; j < m; ++j)
        result.weights(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(j)) = values[t * m + j];
    read_head_rotations(model, *animation, channel.target_node, name, result);
    return result;
  }
  throw Error(name + ": no morph-target weight animation");
}

}  // namespace facetrack
