#pragma once
// Private: reading glTF accessors through tinygltf (dense and sparse), shared by the avatar
// loader and the animation reader.

#include <tiny_gltf.h>

#include <cstddef>
#include <string>
#include <vector>

namespace facetrack::gltf {

// The most elements an accessor may have (docs/architecture.md, "Bad input and limits"): 16,777,216.
constexpr std::size_t kMaxAccessorElements = std::size_t{1} << 24;

// The accessor's elements as doubles, `components` per element (VEC3: 3), sparse substitutions
// applied. Floats and (normalised or not) integer types are accepted. Throws Error prefixed
// with `context` for an accessor whose type, size or buffer ranges are wrong (also when an
// offset, a length or a stride would reach outside its buffer view or the view outside its
// buffer), or that has more than kMaxAccessorElements elements, before any memory is taken.
std::vector<double> read_accessor(const tinygltf::Model& model, int accessor, int components,
                                  const std::string& context);

// The accessor's element count (without reading it); throws Error when it does not exist.
std::size_t accessor_count(const tinygltf::Model& model, int accessor, const std::string& context);

// Integer indices (UNSIGNED_BYTE/SHORT/INT scalars).
std::vector<long> read_indices(const tinygltf::Model& model, int accessor, const std::string& context);

// Loads .glb or .gltf (by extension); throws Error naming the file with tinygltf's message.
// The file and every file it names (buffers, images) must be regular files of at most
// kMaxInputFileBytes (input_file.hpp). Images are not decoded; with keep_image_bytes each Image
// holds its file's bytes as they are (as_is), so that a writer can pass them on untouched.
tinygltf::Model load_model(const std::string& path, bool keep_image_bytes = false);

}  // namespace facetrack::gltf
