// peer_dlib: dlib's 68-point landmarker run over a set of images, as a peer that facetrack is
// compared with. dlib finds the face with its HOG frontal face detector and places the points
// with the regression-tree shape predictor of Kazemi & Sullivan (2014); the model is Debian's
// libdlib-data file. The results go to a results CSV (facetrack/core/results_csv.hpp) for ft-eval.
//
//   build/bin/peer_dlib --images DIR_OR_LIST --data-dir DIR --csv OUT.csv [--upsample 1]
//
// --images is a folder (every image in it) or a list file of names, one a line, with or without
// extension (e.g. ../shared/data/300w-train-dev.txt); names are looked up in --data-dir (default:
// the list's folder) and get ".jpg" when they have no extension.
//
// Caveat for comparisons: dlib's model was trained on the 300-W training images (LFPW, HELEN,
// AFW), which include every image of ../shared/data/300w-train, dev split too. Its figures there
// are figures on its own training data.

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/image_transforms.h>
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <optional>

#include "dlib_peer.hpp"
#include "facetrack/core/dataset.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/results_csv.hpp"

namespace fs = std::filesystem;
using namespace facetrack;

namespace {

using Clock = std::chrono::steady_clock;
using peer::RgbImage;

struct Options {
  fs::path images;
  fs::path data_dir;
  fs::path csv;
  fs::path model = "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";
  int upsample = 1;
};

// ---------------------------------------------------------------------------------------------
// The images to run on

bool has_image_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".bmp" || ext == ".tif" || ext == ".tiff";
}

std::vector<fs::path> images_in_folder(const fs::path& folder) {
  std::vector<fs::path> images;
  for (const auto& entry : fs::directory_iterator(folder))
    if (entry.is_regular_file() && has_image_extension(entry.path())) images.push_back(entry.path());
  std::sort(images.begin(), images.end());
  return images;
}

std::vector<fs::path> images_in_list(const fs::path& list, const fs::path& data_dir) {
  const fs::path folder = data_dir.empty() ? list.parent_path() : data_dir;
  std::vector<fs::path> images;
  for (const std::string& name : read_name_list(list)) {
    fs::path image = folder / name;
    if (!has_image_extension(image)) image += ".jpg";
    std::error_code ec;
    if (!fs::is_regular_file(image, ec))
      throw Error(image.string() + ": image not found (listed in " + list.string() + ")");
    images.push_back(image);
  }
  return images;
}

std::vector<fs::path> input_images(const Options& options) {
  std::error_code ec;
  std::vector<fs::path> images;
  if (fs::is_directory(options.images, ec)) {
    images = images_in_folder(options.images);
  } else if (fs::is_regular_file(options.images, ec)) {
    images = images_in_list(options.images, options.data_dir);
  } else {
    throw Error(options.images.string() + ": neither a folder of images nor a list file");
  }
  if (images.empty()) throw Error(options.images.string() + ": no images");
  return images;
}

// ---------------------------------------------------------------------------------------------
// dlib

RgbImage read_rgb_image(const fs::path& path) {
  const cv::Mat bgr = cv::imread(path.string(), cv::IMREAD_COLOR);
  if (bgr.empty()) throw Error(path.string() + ": cannot read image");
  return peer::to_rgb(bgr);
}

using peer::detect_largest_face;
using peer::Detection;
using peer::load_shape_predictor;
using peer::to_shape;

// Milliseconds spent in each stage, and how often it ran.
struct Timing {
  double detection_ms = 0.0;
  int detections = 0;
  double landmarks_ms = 0.0;
  int landmark_runs = 0;
};

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

ImageResult landmark_image(const fs::path& path, dlib::frontal_face_detector& detector,
                           const dlib::shape_predictor& predictor, int upsample, Timing& timing) {
  const RgbImage image = read_rgb_image(path);
  ImageResult result;
  result.file = path.string();

  const auto detection_start = Clock::now();
  const std::optional<Detection> face = detect_largest_face(detector, image, upsample);
  timing.detection_ms += ms_since(detection_start);
  ++timing.detections;
  if (!face) return result;

  // On the original image: the predictor normalises by the box, so it needs no enlargement.
  const auto landmarks_start = Clock::now();
  const dlib::full_object_detection parts = predictor(image, face->box);
  timing.landmarks_ms += ms_since(landmarks_start);
  ++timing.landmark_runs;
  if (parts.num_parts() != 68)
    throw Error("the dlib model gives " + std::to_string(parts.num_parts()) + " points, not 68");

  result.success = true;
  result.confidence = face->confidence;
  result.shape = to_shape(parts);
  return result;
}

int run(const Options& options) {
  if (options.upsample < 0 || options.upsample > 3) throw Error("--upsample: must be 0 to 3");
  const std::vector<fs::path> images = input_images(options);
  const dlib::shape_predictor predictor = load_shape_predictor(options.model);
  dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();

  Timing timing;
  std::vector<ImageResult> results;
  for (std::size_t i = 0; i < images.size(); ++i) {
    results.push_back(landmark_image(images[i], detector, predictor, options.upsample, timing));
    if ((i + 1) % 50 == 0) std::fprintf(stderr, "peer_dlib: %zu/%zu images\n", i + 1, images.size());
  }
  write_image_results_csv(options.csv, results);

  std::printf("peer_dlib: %zu images, a face found in %d (HOG detector on the image upsampled %d times)\n",
              images.size(), timing.landmark_runs, options.upsample);
  std::printf("detection (HOG, with upsampling): %.2f ms per image\n", timing.detection_ms / timing.detections);
  if (timing.landmark_runs > 0)
    std::printf("landmarks (68-point regression trees): %.3f ms per face\n",
                timing.landmarks_ms / timing.landmark_runs);
  std::printf("results written to %s\n", options.csv.string().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"peer_dlib: dlib's HOG face detector and 68-point shape predictor over a set of images"};
  Options options;
  app.add_option("--images", options.images, "Folder of images, or a list file of names")->required();
  app.add_option("--data-dir", options.data_dir, "Folder of the listed images (default: the list's folder)");
  app.add_option("--csv", options.csv, "Results CSV to write")->required();
  app.add_option("--upsample", options.upsample, "Times the image is doubled before detection (finds small faces)")
      ->capture_default_str();
  app.add_option("--model", options.model, "dlib shape predictor model")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  try {
    return run(options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "peer_dlib: error: %s\n", e.what());
    return 1;
  }
}
