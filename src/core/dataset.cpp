#include "facetrack/core/dataset.hpp"

#include <algorithm>
#include <array>

#include "facetrack/core/error.hpp"
#include "facetrack/core/image.hpp"
#include "facetrack/core/input_file.hpp"
#include "facetrack/core/landmarks.hpp"

namespace fs = std::filesystem;

namespace facetrack {

void DatasetOptions::validate() const {
  if (directory.empty()) throw Error("dataset: no directory given");
  if (num_points <= 0) throw Error("dataset: num_points must be positive");
}

std::vector<std::string> read_name_list(const fs::path& list_file) {
  TextLines lines(list_file, "list file");
  std::vector<std::string> names;
  for (std::string line; lines.next(line);) {
    const auto begin = line.find_first_not_of(" \t\r");
    if (begin == std::string::npos || line[begin] == '#') continue;
    const auto end = line.find_last_not_of(" \t\r");
    names.push_back(line.substr(begin, end - begin + 1));
  }
  return names;
}

namespace {

// The image beside a .pts file: the first of the usual extensions that exists.
fs::path find_image(const fs::path& stem_path) {
  static const std::array<const char*, 8> extensions{".jpg", ".png", ".jpeg", ".bmp", ".JPG", ".PNG", ".tif", ".tiff"};
  for (const char* ext : extensions) {
    fs::path candidate = stem_path;
    candidate += ext;
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec)) return candidate;
  }
  return {};
}

std::vector<std::string> names_in_folder(const fs::path& directory) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(directory)) {
    if (entry.is_regular_file() && entry.path().extension() == ".pts") names.push_back(entry.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string strip_known_extension(const std::string& name) {
  const fs::path p(name);
  const std::string ext = p.extension().string();
  if (ext == ".pts" || ext == ".jpg" || ext == ".png" || ext == ".jpeg" || ext == ".bmp")
    return (p.parent_path() / p.stem()).string();
  return name;
}

LabelledImage load_item(const fs::path& directory, const std::string& name, const DatasetOptions& options) {
  LabelledImage item;
  item.name = fs::path(name).filename().string();
  const fs::path stem_path = directory / name;
  item.pts_path = stem_path;
  item.pts_path += ".pts";
  item.shape = read_pts(item.pts_path, options.num_points);
  item.image_path = find_image(stem_path);
  if (item.image_path.empty()) throw Error(stem_path.string() + ".*: no image beside " + item.pts_path.string());
  if (options.load_images) {
    item.image = read_gray_image(item.image_path);
  }
  return item;
}

}  // namespace

Dataset load_dataset(const DatasetOptions& options) {
  options.validate();
  std::error_code ec;
  if (!fs::is_directory(options.directory, ec)) throw Error(options.directory.string() + ": dataset folder not found");

  std::vector<std::string> names;
  if (options.list_file.empty()) {
    names = names_in_folder(options.directory);
  } else {
    for (const auto& n : read_name_list(options.list_file)) names.push_back(strip_known_extension(n));
  }
  if (names.empty()) {
    throw Error((options.list_file.empty() ? options.directory : options.list_file).string() +
                ": no labelled images (no .pts files / empty list)");
  }

  Dataset dataset;
  dataset.items.reserve(names.size());
  for (const auto& name : names) {
    try {
      dataset.items.push_back(load_item(options.directory, name, options));
    } catch (const Error& e) {
      if (!options.skip_bad) throw;
      dataset.problems.push_back({name, e.what()});
    }
  }
  if (dataset.items.empty()) throw Error(options.directory.string() + ": none of the labelled images could be used");
  return dataset;
}

}  // namespace facetrack
