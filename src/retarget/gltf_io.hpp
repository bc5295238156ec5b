#pragma once
// Private: reading glTF accessors through tinygltf (dense and sparse), shared by the avatar
// loader and the animation reader.

#include <tiny_gltf.h>

#include <string>
#include <vector>

namespace facetrack::gltf {

// The accessor's elements as doubles, `components` per element (VEC3: 3), sparse substitutions
// applied. Floats and (normalised or not) integer types are accepted. Throws Error prefixed
// with `context` for an accessor whose type, size or buffer ranges are wrong.
std::vector<double> read_accessor(const tinygltf::Model& model, int accessor, int components,
                                  const std::string& context);

// Integer indices (UNSIGNED_BYTE/SHORT/INT scalars).
std::vector<long> read_indices(const tinygltf::Model& model, int accessor, const std::string& context);

// Loads .glb or .gltf (by extension); throws Error naming the file with tinygltf's message.
// keep_image_bytes: images are not decoded; each Image holds its file's bytes as they are
// (as_is), so that a writer can pass them on untouched.
tinygltf::Model load_model(const std::string& path, bool keep_image_bytes = false);

}  // namespace facetrack::gltf
