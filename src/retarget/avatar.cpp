#include "facetrack/retarget/avatar.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "facetrack/core/error.hpp"
#include "facetrack/core/file_error.hpp"
#include "facetrack/core/input_file.hpp"

namespace fs = std::filesystem;

namespace facetrack {

namespace {

// The next whitespace-separated token of `text` from `pos`, or an empty view.
std::string_view next_token(std::string_view text, std::size_t& pos) {
  while (pos < text.size() && (text[pos] == ' ' || text[pos] == '\t' || text[pos] == '\r')) ++pos;
  const std::size_t start = pos;
  while (pos < text.size() && text[pos] != ' ' && text[pos] != '\t' && text[pos] != '\r') ++pos;
  return text.substr(start, pos - start);
}

bool parse(std::string_view token, double& value) {
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  return ec == std::errc() && end == token.data() + token.size();
}
bool parse(std::string_view token, long& value) {
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  return ec == std::errc() && end == token.data() + token.size();
}

struct ObjMesh {
  Points3D vertices;
  std::vector<MeshTriangle> triangles;
};

// A face of an OBJ file: its line, and its corners (0-based vertex indices, not yet checked).
struct ObjFace {
  std::size_t line;
  std::vector<long> corners;
};

void read_vertex(std::string_view text, std::size_t& pos, const TextLines& at, std::vector<double>& coordinates) {
  for (int k = 0; k < 3; ++k) {
    double value = 0;
    if (!parse(next_token(text, pos), value) || !std::isfinite(value)) at.fail("bad vertex (expected 'v x y z')");
    coordinates.push_back(value);
  }
}

ObjFace read_face(std::string_view text, std::size_t& pos, const TextLines& at, long vertices_so_far) {
  ObjFace face{at.line_number(), {}};
  for (std::string_view token = next_token(text, pos); !token.empty(); token = next_token(text, pos)) {
    long index = 0;
    if (!parse(token.substr(0, token.find('/')), index) || index == 0) at.fail("bad face index " + in_quotes(token));
    // OBJ is 1-based; a negative index counts back from the last vertex read so far (a positive
    // one is checked once all vertices are read).
    if (index < 0 && index < -vertices_so_far)
      at.fail("face index " + std::to_string(index) + " before the first vertex");
    face.corners.push_back(index > 0 ? index - 1 : vertices_so_far + index);
  }
  if (face.corners.size() < 3) at.fail("a face needs at least 3 vertices");
  return face;
}

// Vertices ("v x y z") and faces ("f a b c ...", a/b/c forms and negative indices accepted,
// polygons of any size fanned); everything else (normals, UVs, groups, materials) is ignored.
ObjMesh read_obj(const fs::path& path) {
  TextLines lines(path, "OBJ file");
  std::vector<double> coordinates;
  std::vector<ObjFace> faces;
  for (std::string line; lines.next(line);) {
    std::size_t pos = 0;
    const std::string_view text(line);
    const std::string_view kind = next_token(text, pos);
    if (kind == "v") read_vertex(text, pos, lines, coordinates);
    if (kind == "f") faces.push_back(read_face(text, pos, lines, static_cast<long>(coordinates.size() / 3)));
  }
  ObjMesh mesh;
  const long count = static_cast<long>(coordinates.size() / 3);
  if (count == 0) throw_file_error(path, 0, "no vertices");
  check_avatar_size(path, count, 0);
  mesh.vertices = Eigen::Map<const Points3D>(coordinates.data(), count, 3);
  for (const ObjFace& face : faces) {
    for (const long i : face.corners)
      if (i >= count)
        throw_file_error(path, face.line,
                         "face index " + std::to_string(i + 1) + " outside the " + std::to_string(count) + " vertices");
    for (std::size_t k = 1; k + 1 < face.corners.size(); ++k)
      mesh.triangles.push_back({static_cast<int>(face.corners[0]), static_cast<int>(face.corners[k]),
                                static_cast<int>(face.corners[k + 1])});
  }
  return mesh;
}

}  // namespace

Avatar::Avatar(Points3D neutral, const std::vector<Points3D>& deltas, std::vector<std::string> names,
               std::vector<MeshTriangle> triangles, std::vector<int> landmarks, std::string source)
    : neutral_(std::move(neutral)),
      names_(std::move(names)),
      triangles_(std::move(triangles)),
      landmarks_(std::move(landmarks)),
      source_(std::move(source)) {
  const Eigen::Index v = neutral_.rows();
  if (v == 0) throw Error(source_ + ": the avatar has no vertices");
  if (!neutral_.allFinite()) throw Error(source_ + ": non-finite neutral vertex coordinates");
  if (deltas.size() != names_.size())
    throw Error(source_ + ": " + std::to_string(deltas.size()) + " blendshapes but " + std::to_string(names_.size()) +
                " names");
  deltas_.resize(3 * v, static_cast<Eigen::Index>(deltas.size()));
  for (std::size_t j = 0; j < deltas.size(); ++j) {
    if (deltas[j].rows() != v)
      throw Error(source_ + ": blendshape " + names_[j] + " has " + std::to_string(deltas[j].rows()) +
                  " vertices, the neutral mesh " + std::to_string(v));
    if (!deltas[j].allFinite()) throw Error(source_ + ": blendshape " + names_[j] + " has non-finite coordinates");
    deltas_.col(static_cast<Eigen::Index>(j)) = Eigen::Map<const Eigen::VectorXd>(deltas[j].data(), 3 * v);
  }
  for (std::size_t j = 0; j < names_.size(); ++j) {
    if (names_[j].empty()) throw Error(source_ + ": blendshape " + std::to_string(j) + " has an empty name");
    for (std::size_t k = 0; k < j; ++k)
      if (names_[k] == names_[j]) throw Error(source_ + ": two blendshapes are named " + names_[j]);
  }
  for (const auto& t : triangles_)
    for (int i : t)
      if (i < 0 || i >= v)
        throw Error(source_ + ": a triangle uses vertex " + std::to_string(i) + " of " + std::to_string(v));
  if (landmarks_.size() != 68)
    throw Error(source_ + ": " + std::to_string(landmarks_.size()) + " landmark vertices (68 expected)");
  for (int i : landmarks_)
    if (i < 0 || i >= v)
      throw Error(source_ + ": landmark vertex " + std::to_string(i) + " outside the " + std::to_string(v) +
                  " vertices");
}

Points3D Avatar::delta(int j) const {
  return Eigen::Map<const Points3D>(deltas_.col(j).data(), num_vertices(), 3);
}

int Avatar::find(const std::string& name) const {
  const auto it = std::find(names_.begin(), names_.end(), name);
  return it == names_.end() ? -1 : static_cast<int>(it - names_.begin());
}

Points3D Avatar::evaluate(const Eigen::VectorXd& coefficients) const {
  if (coefficients.size() != num_blendshapes())
    throw Error(source_ + ": " + std::to_string(coefficients.size()) + " coefficients for " +
                std::to_string(num_blendshapes()) + " blendshapes");
  Points3D mesh = neutral_;
  Eigen::Map<Eigen::VectorXd>(mesh.data(), mesh.size()).noalias() += deltas_ * coefficients;
  return mesh;
}

Points3D Avatar::landmarks(const Eigen::VectorXd& coefficients) const {
  if (coefficients.size() != num_blendshapes())
    throw Error(source_ + ": " + std::to_string(coefficients.size()) + " coefficients for " +
                std::to_string(num_blendshapes()) + " blendshapes");
  Points3D points = landmark_neutral();
  for (int i = 0; i < 68; ++i)
    for (int k = 0; k < 3; ++k) points(i, k) += deltas_.row(3 * landmarks_[i] + k).dot(coefficients);
  return points;
}

Points3D Avatar::landmark_neutral() const {
  Points3D points(68, 3);
  for (int i = 0; i < 68; ++i) points.row(i) = neutral_.row(landmarks_[i]);
  return points;
}

Points3D Avatar::landmark_delta(int j) const {
  Points3D points(68, 3);
  for (int i = 0; i < 68; ++i)
    for (int k = 0; k < 3; ++k) points(i, k) = deltas_(3 * landmarks_[i] + k, j);
  return points;
}

std::vector<int> read_landmark_indices(const fs::path& path, int num_vertices) {
  TextLines lines(path, "landmark vertex file");
  std::vector<int> indices;
  for (std::string line; lines.next(line);) {
    const std::string_view text = std::string_view(line).substr(0, line.find('#'));
    std::size_t pos = 0;
    for (std::string_view token = next_token(text, pos); !token.empty(); token = next_token(text, pos)) {
      long value = 0;
      if (!parse(token, value)) lines.fail(in_quotes(token) + " is not a vertex index");
      if (value < 0 || value >= num_vertices)
        lines.fail("vertex index " + std::to_string(value) + " outside the mesh's " + std::to_string(num_vertices) +
                   " vertices");
      indices.push_back(static_cast<int>(value));
      if (indices.size() > 68) lines.fail("more than 68 landmark vertex indices (iBUG order)");
    }
  }
  if (indices.size() != 68)
    throw_file_error(path, 0, std::to_string(indices.size()) + " landmark vertex indices (68 expected, iBUG order)");
  return indices;
}

void check_avatar_size(const fs::path& path, long vertices, std::size_t blendshapes) {
  if (vertices > kMaxAvatarVertices)
    throw_file_error(
        path, 0, std::to_string(vertices) + " vertices, more than the limit of " + std::to_string(kMaxAvatarVertices));
  if (static_cast<double>(vertices) * static_cast<double>(blendshapes) > static_cast<double>(kMaxAvatarDeltaValues))
    throw_file_error(path, 0,
                     std::to_string(blendshapes) + " blendshapes of " + std::to_string(vertices) +
                         " vertices, more than the limit of " + std::to_string(kMaxAvatarDeltaValues) +
                         " vertex displacements");
}

Avatar load_obj_avatar(const fs::path& folder, const fs::path& landmark_file) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw_file_error(folder, 0, "not an OBJ avatar folder (not a folder)");
  const fs::path neutral_path = folder / "neutral.obj";
  if (!fs::exists(neutral_path, ec))
    throw_file_error(neutral_path, 0, "missing (an OBJ avatar folder needs neutral.obj)");
  ObjMesh neutral = read_obj(neutral_path);
  if (neutral.triangles.empty()) throw_file_error(neutral_path, 0, "no faces");

  // Every other .obj is a blendshape; one that is not a regular file (a pipe would block the
  // read forever) is refused rather than skipped.
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (entry.path().extension() != ".obj" || entry.path().filename() == "neutral.obj") continue;
    require_regular_file(entry.path(), "blendshape OBJ file");
    files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  check_avatar_size(neutral_path, neutral.vertices.rows(), files.size());
  std::vector<Points3D> deltas;
  std::vector<std::string> names;
  for (const auto& file : files) {
    ObjMesh shape = read_obj(file);
    if (shape.vertices.rows() != neutral.vertices.rows())
      throw_file_error(file, 0,
                       std::to_string(shape.vertices.rows()) + " vertices, neutral.obj has " +
                           std::to_string(neutral.vertices.rows()) +
                           " (a blendshape must have the neutral's topology)");
    if (!shape.triangles.empty() && shape.triangles != neutral.triangles)
      throw_file_error(file, 0, "its faces differ from neutral.obj's (a blendshape must have the neutral's topology)");
    deltas.push_back(shape.vertices - neutral.vertices);
    names.push_back(file.stem().string());
  }
  fs::path landmarks = landmark_file;
  if (landmarks.empty()) {
    // In the folder, or beside it (the ICT layout keeps obj/ next to the landmark file).
    landmarks = folder / "landmarks_ibug68.txt";
    if (!fs::exists(landmarks, ec) && fs::exists(folder.parent_path() / "landmarks_ibug68.txt", ec))
      landmarks = folder.parent_path() / "landmarks_ibug68.txt";
  }
  std::vector<int> indices = read_landmark_indices(landmarks, static_cast<int>(neutral.vertices.rows()));
  return Avatar(std::move(neutral.vertices), deltas, std::move(names), std::move(neutral.triangles), std::move(indices),
                folder.string());
}

Avatar load_avatar(const fs::path& path, const fs::path& landmark_file) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return load_obj_avatar(path, landmark_file);
  if (!fs::exists(path, ec))
    throw_file_error(path, 0, "avatar not found (expected a .glb/.gltf file or an OBJ folder)");
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (extension != ".glb" && extension != ".gltf")
    throw_file_error(path, 0, "unknown avatar format (expected a .glb/.gltf file or an OBJ folder)");
  const fs::path landmarks = landmark_file.empty() ? path.parent_path() / "landmarks_ibug68.txt" : landmark_file;
  return load_gltf_avatar(path, landmarks);
}

fs::path beside_avatar(const fs::path& avatar, const std::string& name) {
  std::error_code ec;
  const fs::path folder = fs::is_directory(avatar, ec) ? avatar : avatar.parent_path();
  if (fs::exists(folder / name, ec) || !fs::exists(folder.parent_path() / name, ec)) return folder / name;
  return folder.parent_path() / name;
}

}  // namespace facetrack
