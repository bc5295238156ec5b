// libFuzzer harness: the OBJ avatar folder (load_obj_avatar). The input is the folder's files
// one after another, each starting at a line "#file NAME" (the seeds are real OBJ files cut
// this way): neutral.obj, the blendshape OBJs and landmarks_ibug68.txt; text before the first
// such line is neutral.obj.

#include <cctype>
#include <string_view>
#include <vector>

#include "facetrack/retarget/avatar.hpp"
#include "fuzz_support.hpp"

namespace {

// The folder's files as (name, content), names kept to short plain file names (at most 64 of
// letters, digits, '.', '_', '-'), so that every name can be written and nothing lands outside
// the folder.
std::vector<std::pair<std::string, std::string>> split_files(std::string_view input) {
  std::vector<std::pair<std::string, std::string>> files{{"neutral.obj", {}}};
  constexpr std::string_view kMarker = "#file ";
  std::size_t pos = 0;
  while (pos <= input.size()) {
    const std::size_t end = std::min(input.find('\n', pos), input.size());
    const std::string_view line = input.substr(pos, end - pos);
    if (line.substr(0, kMarker.size()) == kMarker && files.size() < 8) {
      std::string name(line.substr(kMarker.size(), 64));
      for (char& c : name)
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '-') c = '_';
      if (name.empty() || name == "." || name == "..") name = "unnamed.obj";
      files.emplace_back(name, std::string());
    } else {
      files.back().second.append(line).append(end < input.size() ? "\n" : "");
    }
    pos = end + 1;
  }
  return files;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace facetrack;
  namespace fs = std::filesystem;
  const fs::path folder = fuzz::work_folder() / "avatar";
  std::error_code ec;
  fs::remove_all(folder, ec);
  fs::create_directory(folder);
  for (const auto& [name, content] : split_files(std::string_view(reinterpret_cast<const char*>(data), size)))
    fuzz::write_input("avatar/" + name, content);
  fuzz::expect_error_or_success([&] { load_avatar(folder); });
  return 0;
}
