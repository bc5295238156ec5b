// libFuzzer harness: glTF 2.0 avatars through the avatar loader (load_gltf_avatar: tinygltf, then
// the loader's own checks of meshes, morph targets, accessors, buffer views and the files a
// .gltf names), and the animation reader (read_gltf_animation) on the same file. An input that
// starts with the binary magic "glTF" is a .glb, anything else a .gltf (JSON); beside it are a
// landmark file that fits any mesh and one small buffer, "buffer.bin", that a .gltf may name.

#include <string>

#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/gltf_animation.hpp"
#include "fuzz_support.hpp"

namespace {

void write_side_files() {
  static const bool written = [] {
    std::string landmarks;
    for (int i = 0; i < 68; ++i) landmarks += "0\n";
    facetrack::fuzz::write_input("landmarks_ibug68.txt", landmarks);
    const float triangle[18] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 1, 0, 0, 1};
    facetrack::fuzz::write_input("buffer.bin", triangle, sizeof triangle);
    return true;
  }();
  (void)written;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace facetrack;
  write_side_files();
  const bool binary = size >= 4 && std::string(reinterpret_cast<const char*>(data), 4) == "glTF";
  const auto path = fuzz::write_input(binary ? "avatar.glb" : "avatar.gltf", data, size);
  fuzz::expect_error_or_success([&] { load_gltf_avatar(path, fuzz::work_folder() / "landmarks_ibug68.txt"); });
  fuzz::expect_error_or_success([&] { read_gltf_animation(path); });
  return 0;
}
