#include <catch2/catch.hpp>
#include <fstream>

#include "facetrack/core/error.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/gltf_animation.hpp"
#include "retarget_fixtures.hpp"
#include "test_data.hpp"

using namespace facetrack;
using namespace facetrack::testing;

namespace {

void write_landmarks(const std::filesystem::path& path, const std::vector<std::string>& lines) {
  std::ofstream out(path);
  for (const auto& l : lines) out << l << "\n";
}

MorphAnimation still(const Avatar& avatar) {
  MorphAnimation a;
  a.names = avatar.names();
  a.times = {0.0, 1.0};
  a.weights = Eigen::MatrixXd::Zero(2, avatar.num_blendshapes());
  return a;
}

}  // namespace

TEST_CASE("avatar: mesh evaluation is neutral + sum b_j delta_j, also at the landmarks") {
  const Avatar avatar = tiny_avatar();
  const Eigen::VectorXd b = Eigen::Vector3d(0.3, -0.5, 1.0);
  const Points3D expected = avatar.neutral() + 0.3 * avatar.delta(0) - 0.5 * avatar.delta(1) + avatar.delta(2);
  CHECK((avatar.evaluate(b) - expected).cwiseAbs().maxCoeff() < 1e-12);
  const Points3D at_landmarks = avatar.landmarks(b);
  for (int i = 0; i < 68; ++i)
    CHECK((at_landmarks.row(i) - expected.row(avatar.landmark_indices()[static_cast<std::size_t>(i)])).norm() < 1e-12);
  CHECK((avatar.landmark_delta(1).row(3) - avatar.delta(1).row(avatar.landmark_indices()[3])).norm() == 0);
  CHECK(avatar.find("beta") == 1);
  CHECK(avatar.find("delta") == -1);
  CHECK_THROWS_WITH(avatar.evaluate(Eigen::VectorXd::Zero(2)), Catch::Contains("2 coefficients for 3"));
}

TEST_CASE("avatar: the OBJ folder and the glTF file give the same avatar") {
  TempDir dir;
  const Avatar avatar = tiny_avatar();
  write_obj_folder(avatar, dir / "obj");
  const Avatar from_obj = load_avatar(dir / "obj");
  write_gltf_animation(dir / "a.glb", avatar, still(avatar));
  std::filesystem::copy_file(dir / "obj" / "landmarks_ibug68.txt", dir / "landmarks_ibug68.txt");
  const Avatar from_gltf = load_avatar(dir / "a.glb");
  for (const Avatar* a : {&from_obj, &from_gltf}) {
    REQUIRE(a->num_vertices() == avatar.num_vertices());
    CHECK(a->names() == avatar.names());
    CHECK(a->triangles() == avatar.triangles());
    CHECK(a->landmark_indices() == avatar.landmark_indices());
    CHECK((a->neutral() - avatar.neutral()).cwiseAbs().maxCoeff() < 1e-6);  // glTF stores floats
    CHECK((a->delta_matrix() - avatar.delta_matrix()).cwiseAbs().maxCoeff() < 1e-6);
  }
}

TEST_CASE("avatar: bad input is refused with the file and the problem") {
  TempDir dir;
  const Avatar avatar = tiny_avatar();
  write_obj_folder(avatar, dir / "obj");

  SECTION("a blendshape with another vertex count") {
    std::ofstream(dir / "obj" / "beta.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    CHECK_THROWS_WITH(load_avatar(dir / "obj"),
                      Catch::Contains("beta.obj") && Catch::Contains("3 vertices") && Catch::Contains("36"));
  }
  SECTION("no neutral.obj") {
    std::filesystem::remove(dir / "obj" / "neutral.obj");
    CHECK_THROWS_WITH(load_avatar(dir / "obj"), Catch::Contains("neutral.obj") && Catch::Contains("missing"));
  }
  SECTION("a bad OBJ line") {
    std::ofstream(dir / "obj" / "gamma.obj") << "v 0 0\n";
    CHECK_THROWS_WITH(load_avatar(dir / "obj"), Catch::Contains("gamma.obj:1") && Catch::Contains("bad vertex"));
  }
  SECTION("landmark index out of range, not a number, wrong count") {
    std::vector<std::string> lines(68, "1");
    lines[10] = "36";
    write_landmarks(dir / "obj" / "landmarks_ibug68.txt", lines);
    CHECK_THROWS_WITH(load_avatar(dir / "obj"),
                      Catch::Contains("landmarks_ibug68.txt:11") && Catch::Contains("outside"));
    lines[10] = "x1";
    write_landmarks(dir / "obj" / "landmarks_ibug68.txt", lines);
    CHECK_THROWS_WITH(load_avatar(dir / "obj"),
                      Catch::Contains("landmarks_ibug68.txt:11") && Catch::Contains("not a vertex index"));
    lines[10] = "2";
    lines.resize(67);
    write_landmarks(dir / "obj" / "landmarks_ibug68.txt", lines);
    CHECK_THROWS_WITH(load_avatar(dir / "obj"), Catch::Contains("67 landmark vertex indices"));
  }
  SECTION("glTF morph targets without names") {
    // Three vertices, one triangle, one target; the names (mesh.extras.targetNames) left out.
    std::vector<float> data = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 1, 0, 0, 1};
    std::ofstream(dir / "m.bin", std::ios::binary)
        .write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size() * 4));
    std::ofstream(dir / "m.gltf") << R"({"asset":{"version":"2.0"},"buffers":[{"uri":"m.bin","byteLength":72}],
      "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":36}],
      "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
                   {"bufferView":1,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,1],"max":[0,0,1]}],
      "meshes":[{"primitives":[{"attributes":{"POSITION":0},"targets":[{"POSITION":1}]}]}]})";
    CHECK_THROWS_WITH(load_gltf_avatar(dir / "m.gltf", dir / "obj" / "landmarks_ibug68.txt"),
                      Catch::Contains("m.gltf") && Catch::Contains("targetNames"));
  }
  SECTION("not glTF, unknown format, missing") {
    std::ofstream(dir / "x.glb") << "hello";
    CHECK_THROWS_WITH(load_avatar(dir / "x.glb", dir / "obj" / "landmarks_ibug68.txt"),
                      Catch::Contains("x.glb: cannot read glTF"));
    std::ofstream(dir / "x.fbx") << "hello";
    CHECK_THROWS_WITH(load_avatar(dir / "x.fbx"), Catch::Contains("unknown avatar format"));
    CHECK_THROWS_WITH(load_avatar(dir / "none.glb"), Catch::Contains("none.glb: avatar not found"));
  }
}

TEST_CASE("avatar: the ICT face loads the same from glTF and from OBJ", "[shared]") {
  FACETRACK_REQUIRE_SHARED(root, "avatars/ict-face");
  const Avatar gltf = load_avatar(root / "ict-face.glb");
  const Avatar obj = load_avatar(root / "obj");
  CHECK(gltf.num_vertices() == 9409);
  CHECK(gltf.num_blendshapes() == 51);
  CHECK(gltf.triangles().size() == 18460);
  CHECK(obj.triangles().size() == 18460);  // its quads fanned
  CHECK((gltf.neutral() - obj.neutral()).cwiseAbs().maxCoeff() < 1e-5);
  for (int j = 0; j < gltf.num_blendshapes(); ++j) {
    const int k = obj.find(gltf.names()[static_cast<std::size_t>(j)]);
    REQUIRE(k >= 0);
    CHECK((gltf.delta(j) - obj.delta(k)).cwiseAbs().maxCoeff() < 1e-5);
  }
  CHECK(gltf.landmark_indices() == obj.landmark_indices());
  CHECK(gltf.landmark_neutral()(0, 0) == Approx(-7.36302).margin(1e-4));  // ibug68_mean_neutral.txt
}
