#pragma once
// User-specific 3D key shapes (paper section 3): the avatar's blendshapes, moved from the
// avatar's 68 landmark vertices onto the user's 68 3D landmarks, either by deformation transfer
// (Sumner and Popovic 2004, the paper's way), over one triangulation shared by both landmark
// meshes, or as the avatar's own displacements: the way a linear face model such as ICT's gives
// every identity the same expression displacements.

#include <string>
#include <vector>

#include "facetrack/core/enum_words.hpp"
#include "facetrack/retarget/avatar.hpp"

namespace facetrack {

// K0 (68 x 3) and one displacement K_j (68 x 3) per blendshape: a face is K0 + sum_j b_j K_j.
struct KeyShapes {
  Points3D neutral;
  std::vector<Points3D> deltas;
  std::vector<std::string> names;

  int num_shapes() const { return static_cast<int>(deltas.size()); }
  Points3D evaluate(const Eigen::VectorXd& coefficients) const;
};

// The triangulation of the 68 landmarks used for the transfer: Delaunay of the frontal (x, y)
// projection of `landmarks` (e.g. the avatar's neutral landmark vertices), without the
// triangles inside the mouth (all three corners on the inner lips 60-67: those are slivers
// while the mouth is closed, and their deformation gradients would be ill-conditioned).
std::vector<MeshTriangle> landmark_triangulation(const Points3D& landmarks);

// How the avatar's expressions reach another face.
enum class ExpressionTransfer {
  Displacement,  // K_j = the avatar's landmark displacements, unchanged
  Deformation,   // K_j = the avatar's blendshapes moved onto K0 by deformation transfer
};

template <>
struct EnumWords<ExpressionTransfer> {
  static constexpr const char* kind = "expression transfer";
  static constexpr std::array<EnumWord<ExpressionTransfer>, 2> words{
      {{ExpressionTransfer::Displacement, "displacement"}, {ExpressionTransfer::Deformation, "deformation"}}};
};

struct DeformationTransferOptions {
  // Weight of the term that ties each target vertex to the source displacement (scaled by the
  // size ratio of the two meshes), relative to the per-triangle deformation terms. It fixes the
  // translation the deformation gradients leave free; keep it small.
  double anchor_weight = 1e-3;

  void validate() const;  // throws Error
};

// For each deformed source mesh (same vertices and triangles as source_neutral), the target
// mesh whose triangles undergo the same deformation gradients (edge vectors and the scaled
// normal of Sumner and Popovic), by one sparse least-squares solve (Eigen's sparse Cholesky,
// factorised once for all shapes). Throws Error for mismatched sizes.
std::vector<Points3D> deformation_transfer(const Points3D& source_neutral, const std::vector<Points3D>& source_deformed,
                                           const Points3D& target_neutral, const std::vector<MeshTriangle>& triangles,
                                           const DeformationTransferOptions& options = {});

struct KeyShapeOptions {
  ExpressionTransfer expressions = ExpressionTransfer::Deformation;
  DeformationTransferOptions deformation;  // for ExpressionTransfer::Deformation

  void validate() const;  // throws Error
};

// The user's key shapes: K0 = user_neutral (68 x 3, in the avatar's axes and units), K_j the
// transferred displacement of each avatar blendshape.
KeyShapes make_key_shapes(const Avatar& avatar, const Points3D& user_neutral, const KeyShapeOptions& options = {});

}  // namespace facetrack
