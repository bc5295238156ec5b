// glTF 2.0 avatars through Debian's shared tinygltf, and the accessor helpers of gltf_io.hpp.

#include <algorithm>
#include <cstring>
#include <limits>

#include "facetrack/core/error.hpp"
#include "facetrack/core/input_file.hpp"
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

// A pointer to `count` elements of `element_size` bytes, `stride` apart, from `offset` in a buffer
// view, checked against the view's end and the view against its buffer's end. The comparisons
// are written so that no sum can wrap past 2^64 (a hostile file sets offsets near it). A
// `stride` of 0 takes the view's byteStride (0 there: tightly packed).
const unsigned char* view_data(const tinygltf::Model& model, int view_index, std::size_t offset, std::size_t count,
                               std::size_t element_size, std::size_t& stride, const std::string& context) {
  if (view_index < 0 || view_index >= static_cast<int>(model.bufferViews.size()))
    throw Error(context + ": buffer view " + std::to_string(view_index) + " does not exist");
  const tinygltf::BufferView& view = model.bufferViews[static_cast<std::size_t>(view_index)];
  if (view.buffer < 0 || view.buffer >= static_cast<int>(model.buffers.size()))
    throw Error(context + ": buffer " + std::to_string(view.buffer) + " does not exist");
  const std::size_t buffer_size = model.buffers[static_cast<std::size_t>(view.buffer)].data.size();
  if (view.byteOffset > buffer_size || view.byteLength > buffer_size - view.byteOffset)
    throw Error(context + ": buffer view " + std::to_string(view_index) + " runs past the end of its buffer (" +
                std::to_string(buffer_size) + " bytes)");
  if (stride == 0) stride = view.byteStride ? static_cast<std::size_t>(view.byteStride) : element_size;
  if (stride < element_size)
    throw Error(context + ": byteStride " + std::to_string(stride) + " is smaller than an element (" +
                std::to_string(element_size) + " bytes)");
  if (count == 0) return nullptr;
  // offset + (count - 1) * stride + element_size <= byteLength, without overflow.
  const std::size_t length = view.byteLength;
  if (offset > length || element_size > length - offset || count - 1 > (length - offset - element_size) / stride)
    throw Error(context + ": accessor runs past the end of buffer view " + std::to_string(view_index));
  return model.buffers[static_cast<std::size_t>(view.buffer)].data.data() + view.byteOffset + offset;
}

// The accessor's sparse substitutions into `values`.
void apply_sparse(const tinygltf::Model& model, const tinygltf::Accessor& accessor, int components,
                  std::vector<double>& values, const std::string& where) {
  const auto& sparse = accessor.sparse;
  const int index_type = sparse.indices.componentType;
  if (index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
      index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
    throw Error(where + ": sparse indices must be unsigned integers");
  if (sparse.count < 0 || static_cast<std::size_t>(sparse.count) > accessor.count)
    throw Error(where + ": sparse count " + std::to_string(sparse.count) + " for " + std::to_string(accessor.count) +
                " elements");
  if (sparse.indices.byteOffset < 0 || sparse.values.byteOffset < 0)
    throw Error(where + ": negative sparse byteOffset");
  const auto count = static_cast<std::size_t>(sparse.count);
  const auto index_size = static_cast<std::size_t>(size_of(index_type));
  const int size = size_of(accessor.componentType);
  const std::size_t element = static_cast<std::size_t>(size * components);
  // Sparse data is tightly packed, whatever its views' byteStride.
  std::size_t index_stride = index_size, value_stride = element;
  const unsigned char* indices =
      view_data(model, sparse.indices.bufferView, static_cast<std::size_t>(sparse.indices.byteOffset), count,
                index_size, index_stride, where + " sparse indices");
  const unsigned char* data =
      view_data(model, sparse.values.bufferView, static_cast<std::size_t>(sparse.values.byteOffset), count, element,
                value_stride, where + " sparse values");
  for (std::size_t s = 0; s < count; ++s) {
    const auto i = static_cast<std::size_t>(component(indices + s * index_size, index_type, false));
    if (i >= accessor.count) throw Error(where + ": sparse index " + std::to_string(i) + " out of range");
    for (int k = 0; k < components; ++k)
      values[i * components + k] = component(data + s * element + static_cast<std::size_t>(k * size),
                                             accessor.componentType, accessor.normalized);
  }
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
  if (accessor.count > kMaxAccessorElements)
    throw Error(where + ": " + std::to_string(accessor.count) + " elements, more than the limit of " +
                std::to_string(kMaxAccessorElements));
  const std::size_t element = static_cast<std::size_t>(size * components);
  std::size_t stride = 0;
  const unsigned char* data = accessor.bufferView < 0 ? nullptr  // no data: zeros, and sparse substitutions
                                                      : view_data(model, accessor.bufferView, accessor.byteOffset,
                                                                  accessor.count, element, stride, where);
  std::vector<double> values(accessor.count * static_cast<std::size_t>(components), 0.0);
  if (data) {
    for (std::size_t i = 0; i < accessor.count; ++i)
      for (int k = 0; k < components; ++k)
        values[i * components + k] = component(data + i * stride + static_cast<std::size_t>(k * size),
                                               accessor.componentType, accessor.normalized);
  }
  if (accessor.sparse.isSparse) apply_sparse(model, accessor, components, values, where);
  return values;
}

std::size_t accessor_count(const tinygltf::Model& model, int index, const std::string& context) {
  if (index < 0 || index >= static_cast<int>(model.accessors.size()))
    throw Error(context + ": accessor " + std::to_string(index) + " does not exist");
  return model.accessors[static_cast<std::size_t>(index)].count;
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

// tinygltf reads the files a glTF names (buffers, images) through these: only regular files, at
// most kMaxInputFileBytes each (a pipe would block forever, /dev/zero never end), and a uri is a
// path as written (no expansion of '~' or variables).
bool file_exists(const std::string& path, void*) {
  std::error_code ec;
  return fs::exists(path, ec);
}
std::string path_as_written(const std::string& path, void*) {
  return path;
}
bool read_whole_file(std::vector<unsigned char>* out, std::string* error, const std::string& path, void*) {
  try {
    *out = read_file_bytes(path, "file named by the glTF");
    return true;
  } catch (const Error& e) {
    if (error) *error = e.what();
    return false;
  }
}
bool refuse_write(std::string* error, const std::string& path, const std::vector<unsigned char>&, void*) {
  if (error) *error = path + ": the glTF loader writes no files";
  return false;
}
// The avatar needs no texture: images are not decoded (a 30,000 x 30,000 texture would take 3.6 GB).
bool skip_image(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*) {
  return true;
}
// A writer that passes the user's images on untouched keeps their bytes as they are (as_is).
bool keep_bytes(tinygltf::Image* image, const int, std::string*, std::string*, int, int, const unsigned char* bytes,
                int size, void*) {
  image->image.assign(bytes, bytes + size);
  image->as_is = true;
  return true;
}

}  // namespace

tinygltf::Model load_model(const std::string& path, bool keep_image_bytes) {
  const bool binary = [&] {
    std::string extension = fs::path(path).extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return extension == ".glb";
  }();
  const std::vector<std::uint8_t> bytes = read_file_bytes(path, binary ? "glTF binary file" : "glTF file");
  if (bytes.size() > std::numeric_limits<unsigned int>::max())
    throw Error(path + ": the glTF file is too large for its loader");
  tinygltf::TinyGLTF loader;
  loader.SetFsCallbacks({&file_exists, &path_as_written, &read_whole_file, &refuse_write, nullptr});
  loader.SetImageLoader(keep_image_bytes ? &keep_bytes : &skip_image, nullptr);
  tinygltf::Model model;
  std::string error, warning;
  const std::string folder = fs::path(path).parent_path().string();
  const auto length = static_cast<unsigned int>(bytes.size());
  const bool ok = binary ? loader.LoadBinaryFromMemory(&model, &error, &warning, bytes.data(), length, folder)
                         : loader.LoadASCIIFromString(&model, &error, &warning,
                                                      reinterpret_cast<const char*>(bytes.data()), length, folder);
  if (!ok) {
    while (!error.empty() && (error.back() == '\n' || error.back() == '\r')) error.pop_back();
    std::replace(error.begin(), error.end(), '\n', ' ');
    throw Error(path + ": cannot read glTF: " + (error.empty() ? "unknown error" : error));
  }
  return model;
}

}  // namespace gltf

namespace {

// The first mesh that has morph targets, else the first mesh.
std::size_t avatar_mesh_index(const tinygltf::Model& model) {
  for (std::size_t m = 0; m < model.meshes.size(); ++m) {
    const auto& primitives = model.meshes[m].primitives;
    if (!primitives.empty() && !primitives[0].targets.empty()) return m;
  }
  return 0;
}

// mesh.extras.targetNames, one string per morph target.
std::vector<std::string> target_names(const tinygltf::Mesh& mesh, std::size_t num_targets, const std::string& where) {
  std::vector<std::string> names;
  if (num_targets == 0) return names;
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
  return names;
}

// The avatar's size from the accessors' counts, checked before any of them is read.
void check_mesh_size(const tinygltf::Model& model, const tinygltf::Mesh& mesh, std::size_t num_targets,
                     const fs::path& path, const std::string& where) {
  long total_vertices = 0;
  for (const tinygltf::Primitive& primitive : mesh.primitives) {
    const auto position = primitive.attributes.find("POSITION");
    if (position == primitive.attributes.end()) continue;
    const std::size_t count = gltf::accessor_count(model, position->second, where + " POSITION");
    const long vertices = static_cast<long>(std::min<std::size_t>(count, std::numeric_limits<long>::max() / 2));
    check_avatar_size(path, vertices, num_targets);  // then the sum cannot overflow
    total_vertices += vertices;
    check_avatar_size(path, total_vertices, num_targets);
  }
}

// The merged primitives.
struct GltfMesh {
  std::vector<double> positions;            // x0 y0 z0 x1 ...
  std::vector<std::vector<double>> deltas;  // one per morph target, laid out as positions
  std::vector<MeshTriangle> triangles;
};

// Morph target j's POSITION displacements of a primitive with `count` vertices.
std::vector<double> target_deltas(const tinygltf::Model& model, const tinygltf::Primitive& primitive, std::size_t j,
                                  std::size_t count, const std::string& name, const std::string& context) {
  const auto target = primitive.targets[j].find("POSITION");
  if (target == primitive.targets[j].end())
    return std::vector<double>(3 * count, 0.0);  // a target may leave positions alone (e.g. normals only)
  const std::string what = context + " target " + name;
  const std::size_t target_count = gltf::accessor_count(model, target->second, what);
  if (target_count != count)
    throw Error(context + ": morph target " + name + " has " + std::to_string(target_count) +
                " vertices, POSITION has " + std::to_string(count));
  return gltf::read_accessor(model, target->second, 3, what);
}

// The primitive's triangles (its indices, or its vertices in order), numbered from `base`.
void add_triangles(const tinygltf::Model& model, const tinygltf::Primitive& primitive, long base, long count,
                   const std::string& context, std::vector<MeshTriangle>& triangles) {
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

void add_primitive(const tinygltf::Model& model, const tinygltf::Primitive& primitive,
                   const std::vector<std::string>& names, const std::string& context, GltfMesh& mesh) {
  if (primitive.mode != TINYGLTF_MODE_TRIANGLES && primitive.mode != -1)
    throw Error(context + ": mode " + std::to_string(primitive.mode) + " is not triangles");
  const auto position = primitive.attributes.find("POSITION");
  if (position == primitive.attributes.end()) throw Error(context + ": no POSITION attribute");
  if (primitive.targets.size() != names.size())
    throw Error(context + ": " + std::to_string(primitive.targets.size()) + " morph targets, primitive 0 has " +
                std::to_string(names.size()));
  const long base = static_cast<long>(mesh.positions.size() / 3);
  const std::vector<double> points = gltf::read_accessor(model, position->second, 3, context + " POSITION");
  const std::size_t count = points.size() / 3;
  mesh.positions.insert(mesh.positions.end(), points.begin(), points.end());
  for (std::size_t j = 0; j < names.size(); ++j) {
    const std::vector<double> delta = target_deltas(model, primitive, j, count, names[j], context);
    mesh.deltas[j].insert(mesh.deltas[j].end(), delta.begin(), delta.end());
  }
  add_triangles(model, primitive, base, static_cast<long>(count), context, mesh.triangles);
}

}  // namespace

Avatar load_gltf_avatar(const fs::path& path, const fs::path& landmark_file) {
  const std::string name = path.string();
  const tinygltf::Model model = gltf::load_model(name);
  if (model.meshes.empty()) throw Error(name + ": the glTF file has no mesh");
  const std::size_t mesh_index = avatar_mesh_index(model);
  const tinygltf::Mesh& mesh = model.meshes[mesh_index];
  const std::string where = name + ": mesh " + std::to_string(mesh_index);
  if (mesh.primitives.empty()) throw Error(where + " has no primitives");
  const std::size_t num_targets = mesh.primitives[0].targets.size();
  std::vector<std::string> names = target_names(mesh, num_targets, where);
  check_mesh_size(model, mesh, num_targets, path, where);

  GltfMesh merged;
  merged.deltas.resize(num_targets);
  for (std::size_t p = 0; p < mesh.primitives.size(); ++p)
    add_primitive(model, mesh.primitives[p], names, where + " primitive " + std::to_string(p), merged);
  const long num_vertices = static_cast<long>(merged.positions.size() / 3);
  Points3D neutral = Eigen::Map<const Points3D>(merged.positions.data(), num_vertices, 3);
  std::vector<Points3D> delta_points;
  for (const auto& d : merged.deltas) delta_points.push_back(Eigen::Map<const Points3D>(d.data(), num_vertices, 3));
  std::vector<int> landmarks = read_landmark_indices(landmark_file, static_cast<int>(num_vertices));
  return Avatar(std::move(neutral), delta_points, std::move(names), std::move(merged.triangles), std::move(landmarks),
                name);
}

}  // namespace facetrack
