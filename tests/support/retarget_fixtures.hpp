#pragma once
// Small synthetic avatars and key shapes for the retarget tests (no ../shared needed).

#include <cmath>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/key_shapes.hpp"

namespace facetrack::testing {

// A face-like cloud of 68 points: an ellipsoid cap (cm, +z towards the viewer), in iBUG-like
// layout only in that 36 and 45 are apart horizontally.
inline Points3D face_points() {
  Points3D p(68, 3);
  for (int i = 0; i < 68; ++i) {
    const double u = -1.2 + 2.4 * ((i * 7) % 17) / 16.0;  // left-right
    const double v = -1.4 + 2.8 * ((i * 5) % 13) / 12.0;  // down-up
    p.row(i) << 4.0 * std::sin(u), 5.0 * v / 1.4 * 0.9 + 0.05 * i / 68.0, 3.0 * std::cos(u) * std::cos(0.6 * v);
  }
  p.row(36) << -4.5, 1.5, 2.0;
  p.row(45) << 4.5, 1.5, 2.0;
  return p;
}

// Smooth random displacement fields of size about `amplitude` cm.
inline std::vector<Points3D> random_deltas(const Points3D& base, int count, unsigned seed, double amplitude = 0.8) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Points3D> out;
  for (int k = 0; k < count; ++k) {
    Eigen::Matrix3d a;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) a(r, c) = g(rng);
    const Eigen::Vector3d centre(g(rng) * 2, g(rng) * 2, 2.0);
    Points3D d(base.rows(), 3);
    for (Eigen::Index i = 0; i < base.rows(); ++i) {
      const Eigen::Vector3d p = base.row(i).transpose();
      const double falloff = std::exp(-(p - centre).squaredNorm() / 18.0);
      d.row(i) = (amplitude * falloff * (a * (p - centre) / 4.0)).transpose();
    }
    out.push_back(d);
  }
  return out;
}

// A tiny avatar: a 6 x 6 grid (36 vertices, 50 triangles), 3 blendshapes; landmark indices wrap.
inline Avatar tiny_avatar() {
  Points3D neutral(36, 3);
  std::vector<MeshTriangle> triangles;
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) neutral.row(r * 6 + c) << c - 2.5, r - 2.5, 0.3 * std::cos(c) * std::sin(r);
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 5; ++c) {
      const int i = r * 6 + c;
      triangles.push_back({i, i + 1, i + 7});
      triangles.push_back({i, i + 7, i + 6});
    }
  std::vector<Points3D> deltas = random_deltas(neutral, 3, 11, 0.5);
  std::vector<int> landmarks;
  for (int i = 0; i < 68; ++i) landmarks.push_back((i * 5) % 36);
  return Avatar(neutral, deltas, {"alpha", "beta", "gamma"}, triangles, landmarks, "tiny");
}

// Writes `avatar` as an OBJ folder (neutral.obj + one OBJ per blendshape, quads not needed).
inline void write_obj_folder(const Avatar& avatar, const std::filesystem::path& folder, bool with_landmarks = true) {
  std::filesystem::create_directories(folder);
  auto write = [&](const std::filesystem::path& path, const Points3D& v) {
    std::ofstream out(path);
    out.precision(17);
    out << "# test mesh\n";
    for (Eigen::Index i = 0; i < v.rows(); ++i) out << "v " << v(i, 0) << " " << v(i, 1) << " " << v(i, 2) << "\n";
    for (const auto& t : avatar.triangles()) out << "f " << t[0] + 1 << "/1 " << t[1] + 1 << " " << t[2] + 1 << "\n";
  };
  write(folder / "neutral.obj", avatar.neutral());
  for (int j = 0; j < avatar.num_blendshapes(); ++j)
    write(folder / (avatar.names()[static_cast<std::size_t>(j)] + ".obj"), avatar.neutral() + avatar.delta(j));
  if (with_landmarks) {
    std::ofstream out(folder / "landmarks_ibug68.txt");
    out << "# landmark vertices\n";
    for (int i : avatar.landmark_indices()) out << i << "\n";
  }
}

}  // namespace facetrack::testing
