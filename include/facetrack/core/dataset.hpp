#pragma once
// A labelled face dataset: image files paired with their iBUG .pts landmark files.

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "facetrack/core/geometry.hpp"

namespace facetrack {

struct LabelledImage {
  std::string name;  // file stem, e.g. "lfpw_trainset_image_0001"
  std::filesystem::path image_path;
  std::filesystem::path pts_path;
  Shape2D shape;  // 0-based pixel centres
  cv::Mat image;  // 8-bit grey; empty unless DatasetOptions::load_images
};

// One item that could not be used, and why (the message names the file and, where it applies,
// the line).
struct DatasetProblem {
  std::string name;
  std::string reason;
};

struct DatasetOptions {
  // Folder holding NAME.jpg/.png/... beside NAME.pts.
  std::filesystem::path directory;
  // Optional list of names (one per line, with or without extension, '#' comments), relative to
  // `directory`; empty means every .pts file in the folder, sorted by name.
  std::filesystem::path list_file;
  // Decode every image (as 8-bit grey) while loading. When false, images are only checked to
  // exist.
  bool load_images = true;
  // When false (the default) the first bad item throws Error; when true bad items are collected
  // in Dataset::problems and the rest is loaded.
  bool skip_bad = false;
  // Landmarks per .pts file.
  int num_points = 68;

  void validate() const;  // throws Error
};

struct Dataset {
  std::vector<LabelledImage> items;
  std::vector<DatasetProblem> problems;  // only filled with DatasetOptions::skip_bad
};

// Loads the dataset. Throws Error for a missing folder or list, an empty dataset, and (without
// skip_bad) the first bad item.
Dataset load_dataset(const DatasetOptions& options);

// Reads a list file of names (blank lines and '#' comments skipped).
std::vector<std::string> read_name_list(const std::filesystem::path& list_file);

}  // namespace facetrack
