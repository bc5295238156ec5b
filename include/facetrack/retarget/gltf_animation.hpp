#pragma once
// The avatar with its animation as glTF 2.0 (.glb, or .gltf with embedded buffers). The user's own
// avatar file is kept whole (its materials, textures, nodes, skins, cameras, extensions and other
// animations), and one animation named "facetrack" is added with
// - a morph-target "weights" channel on each node that shows the avatar's morph mesh (the first
//   mesh with morph targets, as load_gltf_avatar reads it), and
// - a "rotation" channel on the head's node, when the animation has head rotations: the node
//   named by GltfExportOptions::head_node, else the VRM humanoid's head bone (VRM 0.x or
//   VRMC_vrm 1.0), else a skin joint named "head" (or ending in it, e.g. "J_Bip_C_Head",
//   "mixamorig:Head"), else a node named "head", else the morph mesh's own node.
// Both use one sampler input (the keyframe times, LINEAR). The head turns about its node's origin
// by the tracked rotation, taken in the axes of the morph mesh (glTF's: +y up, +z out of the
// face, +x the face's left, which are the avatar axes of facetrack/core/geometry3d.hpp); images
// that the avatar names by URI are embedded, buffers merged into one. An avatar without a glTF
// file (an OBJ folder) is written as its mesh with morph targets under one node.
// Blender's, three.js's and Unreal's glTF importers play it; the Khronos glTF validator reports no
// error on it (tests/retarget/test_gltf_validator).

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
  // The head's rotation at each time as the tracking CSV gives it ((rx, ry, rz), radians, camera
  // axes: tracking_csv.hpp); empty: no head-rotation channel.
  std::vector<Eigen::Vector3d> head_rotations;
};

struct GltfExportOptions {
  // The avatar's glTF file (.glb/.gltf) to animate, kept whole; empty: the mesh is written from
  // the Avatar itself (an OBJ folder's avatar).
  std::filesystem::path avatar_file;
  // The name of the node the head rotation drives; empty: found as described above.
  std::string head_node;
};

// Writes the avatar and the animation (whose names must be the avatar's, in its order) through
// a temporary file and a rename. Throws Error for mismatched sizes, non-increasing or
// non-finite times or rotations, an avatar file whose morph targets are not the animation's, a
// head_node that is not there, an image that cannot be read, or a write failure.
void write_gltf_animation(const std::filesystem::path& path, const Avatar& avatar, const MorphAnimation& animation,
                          const GltfExportOptions& options = {});

// The animation named "facetrack" (else the first with a morph-weight channel): its morph-weight
// channel with the target names of the mesh it drives, and the head rotations of its rotation
// channel turned back into the tracking CSV's angles (empty without one). Throws Error naming the
// file when there is none or it is malformed.
MorphAnimation read_gltf_animation(const std::filesystem::path& path);

}  // namespace facetrack
