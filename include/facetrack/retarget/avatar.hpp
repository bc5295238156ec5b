#pragma once
// A blendshape avatar: a neutral triangle mesh, one per-vertex displacement (delta) per named
// blendshape, and the 68 vertices that carry the iBUG landmarks.
//
// An animated mesh is neutral + sum_j b_j delta_j. Coordinates are the avatar's own (for the
// ICT face: centimetres, in the avatar axes of facetrack/core/geometry3d.hpp); facetrack never
// rescales them.

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "facetrack/core/geometry3d.hpp"

namespace facetrack {

// Three vertex indices, counter-clockwise seen from outside the surface.
using MeshTriangle = std::array<int, 3>;

class Avatar {
 public:
  Avatar() = default;
  // neutral: V x 3; deltas: one V x 3 matrix per name; triangles index [0, V); landmarks: the
  // 68 landmark vertex indices in iBUG order. `source` names where it came from (for errors and
  // summaries). Throws Error when the sizes do not agree or an index is out of range.
  Avatar(Points3D neutral, const std::vector<Points3D>& deltas, std::vector<std::string> names,
         std::vector<MeshTriangle> triangles, std::vector<int> landmarks, std::string source = "<memory>");

  int num_vertices() const { return static_cast<int>(neutral_.rows()); }
  int num_blendshapes() const { return static_cast<int>(names_.size()); }
  const Points3D& neutral() const { return neutral_; }
  Points3D delta(int j) const;
  // All deltas as one 3V x m matrix: column j is delta_j flattened (x0 y0 z0 x1 ...).
  const Eigen::MatrixXd& delta_matrix() const { return deltas_; }
  const std::vector<std::string>& names() const { return names_; }
  // The index of the blendshape with this name, or -1.
  int find(const std::string& name) const;
  const std::vector<MeshTriangle>& triangles() const { return triangles_; }
  const std::vector<int>& landmark_indices() const { return landmarks_; }
  const std::string& source() const { return source_; }

  // neutral + sum_j b_j delta_j over the whole mesh; `coefficients` has num_blendshapes() values.
  Points3D evaluate(const Eigen::VectorXd& coefficients) const;
  // The same at the 68 landmark vertices only.
  Points3D landmarks(const Eigen::VectorXd& coefficients) const;
  Points3D landmark_neutral() const;
  // delta_j at the 68 landmark vertices.
  Points3D landmark_delta(int j) const;

 private:
  Points3D neutral_;
  Eigen::MatrixXd deltas_;  // 3V x m
  std::vector<std::string> names_;
  std::vector<MeshTriangle> triangles_;
  std::vector<int> landmarks_;
  std::string source_ = "<memory>";
};

// The largest avatar the loaders take (docs/architecture.md, "Bad input and limits"): beyond them a file is
// refused with an Error naming it, before the memory for it is asked for. (The ICT face has
// 9,409 vertices and 51 blendshapes: 479,859 displacements.)
constexpr long kMaxAvatarVertices = 1L << 21;     // 2,097,152
constexpr long kMaxAvatarDeltaValues = 1L << 24;  // vertices x blendshapes: 16,777,216 (400 MB as doubles)

// Throws Error naming `path` when `vertices` or vertices x blendshapes is past those limits.
void check_avatar_size(const std::filesystem::path& path, long vertices, std::size_t blendshapes);

// Loads an avatar from a glTF 2.0 file (.glb or .gltf) or from an OBJ folder (see below), with
// the landmark vertex indices from `landmark_file` (default: landmarks_ibug68.txt beside the
// glTF file, or in the OBJ folder or
// its parent folder).
Avatar load_avatar(const std::filesystem::path& path, const std::filesystem::path& landmark_file = {});

// A file that comes with the avatar at `avatar` (a .glb/.gltf file or an OBJ folder), such as
// its 3D landmark model (ibug68_mean_neutral.txt, ibug68_identity_basis.txt): beside the glTF
// file, or in the OBJ folder, else in that folder's parent when it is there and not in the
// folder. The file need not exist (the caller's load names it when it does not).
std::filesystem::path beside_avatar(const std::filesystem::path& avatar, const std::string& name);

// glTF 2.0: the first mesh that has morph targets (else the first mesh); all its triangle
// primitives, merged; POSITION morph targets (dense or sparse accessors) named by
// mesh.extras.targetNames. Node transforms are ignored: the mesh is used in its own
// coordinates. Throws Error naming the file and the problem (not glTF, no mesh, no names,
// a name count that differs from the target count, non-triangle primitives, bad accessors).
Avatar load_gltf_avatar(const std::filesystem::path& path, const std::filesystem::path& landmark_file);

// OBJ folder: neutral.obj plus one OBJ per blendshape (named by its file stem, sorted by name),
// all with the same vertex count and, where a blendshape OBJ has faces, the same faces.
// Polygons are fanned into triangles. Throws Error naming the file (and line) that is wrong.
Avatar load_obj_avatar(const std::filesystem::path& folder, const std::filesystem::path& landmark_file);

// The landmark vertex file: 68 vertex indices (0-based, iBUG order), one a line, '#' comments.
// Throws Error naming file:line for a non-integer, an index outside [0, num_vertices) or a
// count other than 68.
std::vector<int> read_landmark_indices(const std::filesystem::path& path, int num_vertices);

}  // namespace facetrack
