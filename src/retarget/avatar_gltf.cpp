// glTF 2.0 avatars through Debian's shared tinygltf, and the accessor helpers of gltf_io.hpp.

#include <algorithm>
#include <cstring>

#include "facetrack/core/error.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "retarget/gltf_io.hpp"

namespace fs = std::filesystem;

namespace facetrack {

namespace gltf {

namespace {

int components_of(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR:
      return 1;
    case TINYGLTF_TYPE_VEC2:
      return 2;
    case TINYGLTF_TYPE_VEC3:
      return 3;
    case TINYGLTF_TYPE_VEC4:
      return 4;
    default:
      return -1;
  }
}

int size_of(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return 2;
    case TINYGLTF_COMPONENT_TYPE_INT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return 4;
    case TINYGLTF_COMPONENT_TYPE_DOUBLE:
      return 8;
    default:
      return -1;
  }
}

template <typename T>
T load(const unsigned char* p) {
  T value;
  std::memcpy(&value, p, sizeof value);
  return value;
}

double component(const unsigned char* p, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const double v = load<std::int8_t>(p);
      return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
      const double v = load<std::uint8_t>(p);
      return normalized ? v / 255.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      const double v = load<std::int16_t>(p);
      return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      const double v = load<std::uint16_t>(p);
      return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_INT:
      return load<std::int32_t>(p);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
      return load<std::uint32_t>(p);
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return load<float>(p);
    default:
      return load<double>(p);
  }
}

// A pointer to `count` elements of `element_size` bytes, `stride` apart, in a buffer view,
// checked against the buffer's end.
const unsigned char* view_data(const tinygltf::Model& model, int view_index, std::size_t offset, std::size_t count,
                               std::size_t element_size, std::size_t& stride, const std::string& context) {
  if (view_index < 0 || view_index >= static_cast<int>(model.bufferViews.size()))
    throw Error(context + ": buffer view " + std::to_string(view_index) + " does not exist");
  const tinygltf::BufferView& view = model.bufferViews[static_cast<std::size_t>(view_index)];
  if (view.buffer < 0 || view.buffer >= static_cast<int>(model.buffers.size()))
    throw Error(context + ": buffer " + std::to_string(view.buffer) + " does not exist");
  const tinygltf::Buffer& buffer = model.buffers[static_cast<std::size_t>(view.buffer)];
  stride = view.byteStride ? view.byteStride : element_size;
  const std::size_t needed = count == 0 ? 0 : offset + (count - 1) * stride + element_size;
  if (needed > view.byteLength || view.byteOffset + view.byteLength > buffer.data.size())
    throw Error(context + ": accessor runs past the end of its buffer");
  return buffer.data.data() + view.byteOffset + offset;
}

}  // namespace

std::vector<double> read_accessor(const tinygltf::Model& model, int index, int components, const std::string& context) {
  if (index < 0 || index >= static_cast<int>(model.accessors.size()))
    throw Error(context + ": accessor " + std::to_string(index) + " does not exist");
  const tinygltf::Accessor& accessor = model.accessors[static_cast<std::size_t>(index)];
  const std::string where = context + " (accessor " + std::to_string(index) + ")";
  if (components_of(accessor.type) != components)
    throw Error(where + ": expected " + std::to_string(components) + " components per element");
  const int size = size_of(accessor.componentType);
  if (size < 0) throw Error(where + ": unknown component type " + std::to_string(accessor.componentType));
  const std::size_t element = static_cast<std::size_t>(size * components);
  std::vector<double> values(accessor.count * static_cast<std::size_t>(components), 0.0);
  if (accessor.bufferView >= 0) {
    std::size_t stride = 0;
    const unsigned char* data =
        view_data(model, accessor.bufferView, accessor.byteOffset, accessor.count, element, stride, where);
    for (std::size_t i = 0; i < accessor.count; ++i)
      for (int k = 0; k < components; ++k)
        values[i * components + k] = component(data + i * stride + static_cast<std::size_t>(k * size),
                                               accessor.componentType, accessor.normalized);
  }
  if (accessor.sparse.isSparse) {
    const int count = accessor.sparse.count;
    const int index_size = size_of(accessor.sparse.indices.componentType);
    if (count < 0 || index_size < 0 || index_size > 4) throw Error(where + ": bad sparse accessor");
    std::size_t index_stride = 0, value_stride = 0;
    const unsigned char* indices = view_data(
        model, accessor.sparse.indices.bufferView, static_cast<std::size_t>(accessor.sparse.indices.byteOffset),
        static_cast<std::size_t>(count), static_cast<std::size_t>(index_size), index_stride, where + " sparse indices");
    const unsigned char* data =
        view_data(model, accessor.sparse.values.bufferView, static_cast<std::size_t>(accessor.sparse.values.byteOffset),
                  static_cast<std::size_t>(count), element, value_stride, where + " sparse values");
    index_stride = static_cast<std::size_t>(index_size);  // sparse data is tightly packed
    value_stride = element;
    for (int s = 0; s < count; ++s) {
      const auto i = static_cast<std::size_t>(component(indices + static_cast<std::size_t>(s) * index_stride,
                                                        accessor.sparse.indices.componentType, false));
      if (i >= accessor.count) throw Error(where + ": sparse index " + std::to_string(i) + " out of range");
      for (int k = 0; k < components; ++k)
        values[i * components + k] =
            component(data + static_cast<std::size_t>(s) * value_stride + static_cast<std::size_t>(k * size),
                      accessor.componentType, accessor.normalized);
    }
  }
  return values;
}

std::vector<long> read_indices(const tinygltf::Model& model, int index, const std::string& context) {
  if (index >= 0 && index < static_cast<int>(model.accessors.size())) {
    const int type = model.accessors[static_cast<std::size_t>(index)].componentType;
    if (type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
      throw Error(context + " (accessor " + std::to_string(index) + "): indices must be unsigned integers");
  }
  const std::vector<double> values = read_accessor(model, index, 1, context);
  return std::vector<long>(values.begin(), values.end());
}

namespace {

bool keep_bytes(tinygltf::Image* image, const int, std::string*, std::string*, int, int, const unsigned char* bytes,
                int size, void*) {
  image->image.assign(bytes, bytes + size);
  image->as_is = true;
  return true;
}

}  // namespace

tinygltf::Model load_model(const std::string& path, bool keep_image_bytes) {
  tinygltf::TinyGLTF loader;
  if (keep_image_bytes) loader.SetImageLoader(&keep_bytes, nullptr);
  tinygltf::Model model;
  std::string error, warning;
  std::string extension = fs::path(path).extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  const bool ok = extension == ".glb" ? loader.LoadBinaryFromFile(&model, &error, &warning, path)
                                      : loader.LoadASCIIFromFile(&model, &error, &warning, path);
  if (!ok) {
    while (!error.empty() && (error.back() == '\n' || error.back() == '\r')) error.pop_back();
    std::replace(error.begin(), error.end(), '\n', ' ');
    throw Error(path + ": cannot read glTF: " + (error.empty() ? "unknown error" : error));
  }
  return model;
}

}  // namespace gltf

Avatar load_gltf_avatar(const fs::path& path, const fs::path& landmark_file) {
  const std::string name = path.string();
  const tinygltf::Model model = gltf::load_model(name);
  if (model.meshes.empty()) throw Error(name + ": the glTF file has no mesh");
  std::size_t mesh_index = 0;
  for (std::size_t m = 0; m < model.meshes.size(); ++m) {
    const auto& primitives = model.meshes[m].primitives;
    if (!primitives.empty() && !primitives[0].targets.empty()) {
      mesh_index = m;
      break;
    }
  }
  const tinygltf::Mesh& mesh = model.meshes[mesh_index];
  const std::string where = name + ": mesh " + std::to_string(mesh_index);
  if (mesh.primitives.empty()) throw Error(where + " has no primitives");
  const std::size_t num_targets = mesh.primitives[0].targets.size();

  std::vector<std::string> names;
  if (num_targets > 0) {
    const tinygltf::Value& extras = mesh.extras;
    if (!extras.IsObject() || !extras.Has("targetNames") || !extras.Get("targetNames").IsArray())
      throw Error(where + ": " + std::to_string(num_targets) +
                  " morph targets but no names (mesh.extras.targetNames is missing)");
    const tinygltf::Value& list = extras.Get("targetNames");
    if (list.ArrayLen() != num_targets)
      throw Error(where + ": " + std::to_string(list.ArrayLen()) + " names in extras.targetNames for " +
                  std::to_string(num_targets) + " morph targets");
    for (std::size_t j = 0; j < num_targets; ++j) {
      const tinygltf::Value& entry = list.Get(static_cast<int>(j));
      if (!entry.IsString()) throw Error(where + ": extras.targetNames[" + std::to_string(j) + "] is not a string");
      names.push_back(entry.Get<std::string>());
    }
  }

  std::vector<double> positions;
  std::vector<std::vector<double>> deltas(num_targets);
  std::vector<MeshTriangle> triangles;
  for (std::size_t p = 0; p < mesh.primitives.size(); ++p) {
    const tinygltf::Primitive& primitive = mesh.primitives[p];
    const std::string context = where + " primitive " + std::to_string(p);
    if (primitive.mode != TINYGLTF_MODE_TRIANGLES && primitive.mode != -1)
      throw Error(context + ": mode " + std::to_string(primitive.mode) + " is not triangles");
    const auto position = primitive.attributes.find("POSITION");
    if (position == primitive.attributes.end()) throw Error(context + ": no POSITION attribute");
    if (primitive.targets.size() != num_targets)
      throw Error(context + ": " + std::to_string(primitive.targets.size()) + " morph targets, primitive 0 has " +
                  std::to_string(num_targets));
    const long base = static_cast<long>(positions.size() / 3);
    const std::vector<double> points = gltf::read_accessor(model, position->second, 3, context + " POSITION");
    const long count = static_cast<long>(points.size() / 3);
    positions.insert(positions.end(), points.begin(), points.end());
    for (std::size_t j = 0; j < num_targets; ++j) {
      const auto target = primitive.targets[j].find("POSITION");
      std::vector<double> delta;
      if (target == primitive.targets[j].end()) {
        delta.assign(points.size(), 0.0);  // a target may leave positions alone (e.g. normals only)
      } else {
        delta = gltf::read_accessor(model, target->second, 3, context + " target " + names[j]);
        if (delta.size() != points.size())
          throw Error(context + ": morph target " + names[j] + " has " + std::to_string(delta.size() / 3) +
                      " vertices, POSITION has " + std::to_string(count));
      }
      deltas[j].insert(deltas[j].end(), delta.begin(), delta.end());
    }
    std::vector<long> indices;
    if (primitive.indices >= 0) {
      indices = gltf::read_indices(model, primitive.indices, context + " indices");
    } else {
      for (long i = 0; i < count; ++i) indices.push_back(i);
    }
    if (indices.size() % 3 != 0) throw Error(context + ": index count is not a multiple of 3");
    for (std::size_t t = 0; t < indices.size(); t += 3) {
      MeshTriangle triangle{};
      for (int k = 0; k < 3; ++k) {
        if (indices[t + k] < 0 || indices[t + k] >= count)
          throw Error(context + ": index " + std::to_string(indices[t + k]) + " outside the " + std::to_string(count) +
                      " vertices");
        triangle[k] = static_cast<int>(base + indices[t + k]);
      }
      triangles.push_back(triangle);
    }
  }
  const long num_vertices = static_cast<long>(positions.size() / 3);
  Points3D neutral = Eigen::Map<const Points3D>(positions.data(), num_vertices, 3);
  std::vector<Points3D> delta_points;
  for (const auto& d : deltas) delta_points.push_back(Eigen::Map<const Points3D>(d.data(), num_vertices, 3));
  std::vector<int> landmarks = read_landmark_indices(landmark_file, static_cast<int>(num_vertices));
  return Avatar(std::move(neutral), delta_points, std::move(names), std::move(triangles), std::move(landmarks), name);
}

}  // namespace facetrack
