#pragma once
// The avatar with its animation as a glTF 2.0 binary (.glb): the mesh with its morph targets
// (names in mesh.extras.targetNames), and one animation whose sampler drives the node's morph
// target weights (channel path "weights", LINEAR interpolation, one keyframe per given time).
// Blender's and three.js's glTF importers play it.

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "facetrack/retarget/avatar.hpp"

namespace facetrack {

struct MorphAnimation {
  std::vector<double> times;       // seconds, strictly increasing
  Eigen::MatrixXd weights;         // times.size() x blendshapes
  std::vector<std::string> names;  // the blendshapes (the mesh's morph targets), in column order
};

// Writes the avatar and the animation (whose names must be the avatar's, in its order) through
// a temporary file and a rename. Throws Error for mismatched sizes, non-increasing or
// non-finite times, or a write failure.
void write_gltf_animation(const std::filesystem::path& path, const Avatar& avatar, const MorphAnimation& animation);

// The first animation's morph-weight channel of a glTF file, with the target names of the mesh
// it drives. Throws Error naming the file when there is none or it is malformed.
MorphAnimation read_gltf_animation(const std::filesystem::path& path);

}  // namespace facetrack
