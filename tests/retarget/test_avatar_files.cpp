// Hostile avatar files (issue 20): the glTF loader's own checks on buffer views, accessors and
// the files a glTF names, the OBJ reader's faces, and the size limits. Each input is the smallest
// that showed the problem.

#include <sys/stat.h>

#include <catch2/catch.hpp>
#include <cstdint>
#include <fstream>

#include "facetrack/core/error.hpp"
#include "facetrack/core/input_file.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "test_data.hpp"

using namespace facetrack;
using facetrack::testing::TempDir;
namespace fs = std::filesystem;

namespace {

std::string little_endian(std::uint32_t v) {
  return {static_cast<char>(v), static_cast<char>(v >> 8), static_cast<char>(v >> 16), static_cast<char>(v >> 24)};
}

// A .glb: the 12-byte header, the JSON chunk and the BIN chunk, each padded to 4 bytes.
std::string glb(std::string json, std::string bin) {
  while (json.size() % 4) json += ' ';
  while (bin.size() % 4) bin += '\0';
  const auto total = static_cast<std::uint32_t>(12 + 8 + json.size() + 8 + bin.size());
  return "glTF" + little_endian(2) + little_endian(total) + little_endian(static_cast<std::uint32_t>(json.size())) +
         "JSON" + json + little_endian(static_cast<std::uint32_t>(bin.size())) + std::string("BIN\0", 4) + bin;
}

// One triangle and one morph target "a" of its three vertices: 72 bytes of floats.
std::string triangle_bin() {
  const float data[18] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 1, 0, 0, 1};
  return std::string(reinterpret_cast<const char*>(data), sizeof data);
}

// The triangle avatar's JSON, with `views` and `accessors` to choose; `buffer` is the buffer
// object (a .glb's BIN chunk when it has no uri).
std::string triangle_json(const std::string& views, const std::string& accessors,
                          const std::string& buffer = R"({"byteLength":72})") {
  return R"({"asset":{"version":"2.0"},"buffers":[)" + buffer + R"(],"bufferViews":[)" + views + R"(],"accessors":[)" +
         accessors +
         R"(],"meshes":[{"primitives":[{"attributes":{"POSITION":0},"targets":[{"POSITION":1}]}],
            "extras":{"targetNames":["a"]}}]})";
}

const std::string kViews =
    R"({"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":36})";
const std::string kAccessors = R"({"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"},
                                  {"bufferView":1,"componentType":5126,"count":3,"type":"VEC3"})";

struct AvatarDir {
  TempDir dir;
  AvatarDir() {
    std::ofstream landmarks(dir / "landmarks_ibug68.txt");
    for (int i = 0; i < 68; ++i) landmarks << i % 3 << "\n";
  }
  fs::path write(const std::string& name, const std::string& bytes) const {
    std::ofstream(dir / name, std::ios::binary) << bytes;
    return dir / name;
  }
  Avatar load(const fs::path& path) const { return load_gltf_avatar(path, dir / "landmarks_ibug68.txt"); }
};

}  // namespace

TEST_CASE("glTF: the minimal triangle avatar loads, from a .glb and from a .gltf with a .bin") {
  const AvatarDir a;
  const Avatar from_glb = a.load(a.write("t.glb", glb(triangle_json(kViews, kAccessors), triangle_bin())));
  CHECK(from_glb.num_vertices() == 3);
  CHECK(from_glb.names() == std::vector<std::string>{"a"});
  a.write("t.bin", triangle_bin());
  const Avatar from_gltf =
      a.load(a.write("t.gltf", triangle_json(kViews, kAccessors, R"({"uri":"t.bin","byteLength":72})")));
  CHECK(from_gltf.delta_matrix() == from_glb.delta_matrix());
}

// Issue 20: byteOffset + byteLength wrapping past 2^64 (both 2^63) crashed three tools.
TEST_CASE("glTF: buffer views and accessors reaching outside their buffer are refused, also when the sums wrap") {
  const AvatarDir a;
  const std::string bin = triangle_bin();
  const auto refused = [&](const std::string& views, const std::string& accessors, const std::string& message) {
    const fs::path path = a.write("bad.glb", glb(triangle_json(views, accessors), bin));
    CHECK_THROWS_WITH(a.load(path), Catch::Contains("bad.glb") && Catch::Contains(message));
  };
  const std::string wrapped_view = R"({"buffer":0,"byteOffset":9223372036854775808,"byteLength":9223372036854775808})";
  refused(wrapped_view + "," + kViews, kAccessors, "buffer view 0 runs past the end of its buffer");
  refused(R"({"buffer":0,"byteOffset":18446744073709551600,"byteLength":16},)" + kViews, kAccessors,
          "buffer view 0 runs past the end of its buffer");
  refused(kViews, R"({"bufferView":0,"byteOffset":18446744073709551600,"componentType":5126,"count":3,"type":"VEC3"},
                     {"bufferView":1,"componentType":5126,"count":3,"type":"VEC3"})",
          "accessor runs past the end of buffer view 0");
  refused(kViews, R"({"bufferView":0,"byteOffset":4,"componentType":5126,"count":3,"type":"VEC3"},
                     {"bufferView":1,"componentType":5126,"count":3,"type":"VEC3"})",
          "accessor runs past the end of buffer view 0");
  refused(R"({"buffer":0,"byteOffset":0,"byteLength":36,"byteStride":4},)" + kViews, kAccessors,
          "byteStride 4 is smaller than an element (12 bytes)");
}

// Issue 20: an accessor count of 3e8 gave "error: out of memory" with no file name.
TEST_CASE("glTF: a huge accessor count is refused, naming the file, before memory is asked for") {
  const AvatarDir a;
  const std::string zeros = R"({"componentType":5126,"count":300000000,"type":"VEC3"})";
  const fs::path path = a.write("huge.glb", glb(triangle_json(kViews, zeros + "," + zeros), triangle_bin()));
  CHECK_THROWS_WITH(a.load(path), Catch::Contains("huge.glb: 300000000 vertices, more than the limit of 2097152"));
  const std::string big = R"({"componentType":5126,"count":3000000,"type":"VEC3"})";
  const fs::path many = a.write("many.glb", glb(triangle_json(kViews, big + "," + big), triangle_bin()));
  CHECK_THROWS_WITH(a.load(many), Catch::Contains("many.glb: 3000000 vertices, more than the limit of 2097152"));
}

// Issue 20: a .gltf whose buffer uri names a FIFO blocked forever.
TEST_CASE("glTF: the files a glTF names must be regular files within the size limit") {
  const AvatarDir a;
  REQUIRE(::mkfifo((a.dir / "fifo.bin").c_str(), 0600) == 0);
  fs::create_symlink("/dev/zero", a.dir / "zero.bin");
  fs::create_directory(a.dir / "folder.bin");
  {
    std::ofstream(a.dir / "big.bin").flush();
    fs::resize_file(a.dir / "big.bin", kMaxInputFileBytes + 1);  // sparse: no disk space taken
  }
  for (const auto& [uri, message] : {std::pair<std::string, std::string>{"fifo.bin", "is not a regular file"},
                                     {"zero.bin", "is not a regular file"},
                                     {"/dev/zero", "File not found"},
                                     {"folder.bin", "is a folder"},
                                     {"big.bin", "more than the limit of 1073741824"}}) {
    const fs::path path =
        a.write("t.gltf", triangle_json(kViews, kAccessors, R"({"uri":")" + uri + R"(","byteLength":72})"));
    INFO(uri);
    CHECK_THROWS_WITH(a.load(path), Catch::Contains("t.gltf: cannot read glTF") && Catch::Contains(message));
  }
  REQUIRE(::mkfifo((a.dir / "pipe.glb").c_str(), 0600) == 0);
  CHECK_THROWS_WITH(a.load(a.dir / "pipe.glb"), Catch::Contains("pipe.glb: glTF binary file is not a regular file"));
}

// Issue 20: tinygltf's messages quote the file's bytes, invalid UTF-8 and NUL included.
TEST_CASE("glTF: a message that quotes the file's bytes is one printable line") {
  const AvatarDir a;
  const fs::path path = a.write("utf.gltf", std::string("{\"asset\":{\"version\":\"2.0\"}, \"\xff\x01\0\"", 34));
  try {
    a.load(path);
    FAIL("loaded");
  } catch (const Error& e) {
    const std::string message = e.what();
    CHECK_THAT(message, Catch::StartsWith(path.string() + ": cannot read glTF"));
    for (const char c : message) CHECK((static_cast<unsigned char>(c) >= 0x20 && static_cast<unsigned char>(c) < 0x7f));
  }
}

// Issue 20: faces with more than 64 corners were cut to 64, and the corners past 64 unchecked.
TEST_CASE("OBJ: a face of any size is fanned whole, and every corner is checked") {
  TempDir dir;
  std::string vertices;
  for (int i = 0; i < 70; ++i) vertices += "v " + std::to_string(i) + " " + std::to_string(i % 7) + " 0\n";
  std::string face = "f";
  for (int i = 1; i <= 70; ++i) face += " " + std::to_string(i);
  std::ofstream(dir / "landmarks_ibug68.txt") << [] {
    std::string text;
    for (int i = 0; i < 68; ++i) text += std::to_string(i) + "\n";
    return text;
  }();
  fs::create_directory(dir / "obj");
  std::ofstream(dir / "obj" / "neutral.obj") << vertices << face << "\n";
  const Avatar avatar = load_avatar(dir / "obj");
  CHECK(avatar.triangles().size() == 68);
  CHECK(avatar.triangles().back() == MeshTriangle{0, 68, 69});

  std::ofstream(dir / "obj" / "neutral.obj") << vertices << face << " 99999999\n";
  CHECK_THROWS_WITH(load_avatar(dir / "obj"),
                    Catch::Contains("neutral.obj:71: face index 99999999 outside the 70 vertices"));
  std::ofstream(dir / "obj" / "neutral.obj") << "f -1 -2 -3\n" << vertices;
  CHECK_THROWS_WITH(load_avatar(dir / "obj"), Catch::Contains("neutral.obj:1: face index -1 before the first vertex"));
}

// Issue 20: the regular-file rule applies to the OBJ folder's files too.
TEST_CASE("OBJ: a blendshape file that is a pipe is refused, not read or skipped") {
  TempDir dir;
  fs::create_directory(dir / "obj");
  std::ofstream(dir / "obj" / "neutral.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  {
    std::ofstream landmarks(dir / "obj" / "landmarks_ibug68.txt");
    for (int i = 0; i < 68; ++i) landmarks << "0\n";
  }
  REQUIRE(::mkfifo((dir / "obj" / "smile.obj").c_str(), 0600) == 0);
  CHECK_THROWS_WITH(load_avatar(dir / "obj"), Catch::Contains("smile.obj: blendshape OBJ file is not a regular file"));
}
