// ft-track --images: the landmarks of every image of a set, one CSV row per image.

#include <omp.h>

#include <chrono>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "app_common.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/image.hpp"
#include "facetrack/core/output_file.hpp"
#include "facetrack/core/results_csv.hpp"
#include "facetrack/track/drawing.hpp"
#include "facetrack/track/face_model.hpp"
#include "facetrack/track/image_aligner.hpp"
#include "track_modes.hpp"

namespace fs = std::filesystem;

namespace facetrack::apps {

namespace {

struct ImageJob {
  ImageResult result;
  std::string problem;  // why an image could not be read
  double fit_ms = 0.0;
  double detect_ms = 0.0;
  int boxes_fitted = 0;
};

void write_overlay(const fs::path& folder, const fs::path& image_path, const ImageAlignment& alignment) {
  cv::Mat bgr = cv::imread(image_path.string(), cv::IMREAD_COLOR);
  if (bgr.empty()) return;
  if (alignment.found) {
    // The detection's box, turned as the rotated search found it.
    const cv::Rect2d& box = alignment.detection.box;
    const cv::RotatedRect turned(
        cv::Point2f(static_cast<float>(box.x + 0.5 * box.width), static_cast<float>(box.y + 0.5 * box.height)),
        cv::Size2f(static_cast<float>(box.width), static_cast<float>(box.height)),
        static_cast<float>(alignment.detection.rotation * 180.0 / 3.14159265358979323846));
    cv::Point2f corners[4];
    turned.points(corners);
    for (int k = 0; k < 4; ++k) cv::line(bgr, corners[k], corners[(k + 1) % 4], cv::Scalar(255, 160, 0), 1);
    draw_landmarks(bgr, alignment.fit.shape);
  }
  std::vector<std::uint8_t> bytes;
  cv::imencode(".jpg", bgr, bytes);
  write_file_atomically(folder / (image_path.stem().string() + ".overlay.jpg"), bytes);
}

// Refuses, before any work, outputs that would replace an input or each other, or that cannot
// be written, and an overlay folder that is the images folder (the next run would read the
// overlays as images).
void check_image_outputs(const ImageModeOptions& options, const fs::path& model_path,
                         const std::vector<fs::path>& paths) {
  std::vector<NamedFile> inputs{{"--model", model_path},
                                {"--images", options.images},
                                {"--landmarks-3d", options.landmarks_3d},
                                {"--cascade", options.detector.frontal_cascade}};
  for (const fs::path& path : paths) inputs.push_back({"--images", path});
  std::vector<NamedFile> outputs{{"--csv", options.csv}};
  if (!options.overlay.empty()) {
    std::error_code ec;
    if (fs::exists(options.overlay, ec) && !fs::is_directory(options.overlay, ec))
      throw Error(options.overlay.string() + ": --overlay must be a folder (this is a file)");
    const bool overlay_exists = fs::is_directory(options.overlay, ec);
    std::set<std::string> stems;
    for (const fs::path& path : paths) {
      if (fs::equivalent(path.parent_path().empty() ? "." : path.parent_path(), options.overlay, ec))
        throw Error(options.overlay.string() + ": --overlay is a folder of the images; give another folder");
      if (!stems.insert(path.stem().string()).second)
        throw Error(path.string() + ": another image has the same name, so their overlays would overwrite each other");
      if (overlay_exists) outputs.push_back({"--overlay", options.overlay / (path.stem().string() + ".overlay.jpg")});
    }
  }
  check_outputs(inputs, outputs);
}

}  // namespace

int track_images(const ImageModeOptions& options) {
  if (options.threads < 1 || options.threads > kMaxThreads)
    throw apps::UsageError("--threads must be in [1, " + std::to_string(kMaxThreads) + "]");
  const std::filesystem::path model_path = options.model.empty() ? default_model_path() : options.model;
  const std::vector<fs::path> paths = list_images(options.images, options.image_root);
  check_image_outputs(options, model_path, paths);
  const FaceModel model = FaceModel::load(model_path);
  std::fprintf(stderr, "ft-track: model %s\n", model_path.string().c_str());
  std::error_code ec;
  if (!options.overlay.empty()) {
    // The folder itself is made, not missing parents (as --csv needs its folder to exist).
    fs::create_directory(options.overlay, ec);
    if (!fs::is_directory(options.overlay, ec))
      throw Error(options.overlay.string() + ": cannot create the overlay folder (does its parent exist?)");
  }

  std::vector<ImageJob> jobs(paths.size());
  Progress progress("images", static_cast<int>(paths.size()));
  int done = 0;
  const auto start = std::chrono::steady_clock::now();
  // One aligner up front, so that a bad detector setup fails here with its message.
  const ProfileRefitOptions profile_refit =
      profile_refit_options(model, options.profile_views, options.profile_yaw, options.landmarks_3d);
  {
    ImageAligner check(model, options.fit, options.detector, profile_refit, options.refinement, options.mirrored_fit,
                       options.fine_texture_step, options.response_map_step);
  }
  const int threads = std::min(options.threads, static_cast<int>(std::max<std::size_t>(1, paths.size())));
#pragma omp parallel num_threads(threads)
  {
    ImageAligner aligner(model, options.fit, options.detector, profile_refit, options.refinement, options.mirrored_fit,
                         options.fine_texture_step, options.response_map_step);
#pragma omp for schedule(dynamic)
    for (int i = 0; i < static_cast<int>(paths.size()); ++i) {
      ImageJob& job = jobs[i];
      job.result.file = paths[i].string();
      try {
        const cv::Mat gray = read_gray_image(paths[i]);
        const auto t0 = std::chrono::steady_clock::now();
        const ImageAlignment alignment = aligner.align(gray);
        const double total_ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        job.fit_ms = 1000.0 * alignment.fit_seconds;
        job.detect_ms = total_ms - job.fit_ms;
        job.boxes_fitted = alignment.boxes_fitted;
        job.result.success = alignment.found;
        if (alignment.found) {
          job.result.confidence = alignment.fit.confidence;
          job.result.shape = alignment.fit.shape;
        }
        if (!options.overlay.empty()) write_overlay(options.overlay, paths[i], alignment);
      } catch (const Error& e) {
        job.problem = e.what();
      }
#pragma omp critical
      progress.update(++done);
    }
  }
  progress.finish();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::vector<ImageResult> results;
  int found = 0, unreadable = 0;
  double fit_ms = 0.0, detect_ms = 0.0;
  int boxes_fitted = 0;
  for (const auto& job : jobs) {
    if (!job.problem.empty()) {
      std::fprintf(stderr, "ft-track: warning: %s\n", job.problem.c_str());
      ++unreadable;
    }
    found += job.result.success;
    fit_ms += job.fit_ms;
    detect_ms += job.detect_ms;
    boxes_fitted += job.boxes_fitted;
    results.push_back(job.result);
  }
  if (unreadable == static_cast<int>(paths.size()))
    throw Error(options.images.string() + ": none of the " + std::to_string(paths.size()) +
                " images could be read (see the warnings above)");
  write_image_results_csv(options.csv, results);
  const double images = static_cast<double>(std::max<std::size_t>(1, paths.size()));
  std::fprintf(stderr,
               "ft-track: %zu images, face found in %d (%.1f%%), %d unreadable; %.1f s (%d thread%s), detection "
               "%.1f ms and fit %.2f ms per image (%d boxes fitted)\n",
               paths.size(), found, 100.0 * found / images, unreadable, seconds, options.threads,
               options.threads == 1 ? "" : "s", detect_ms / images, fit_ms / images, boxes_fitted);
  return 0;
}

}  // namespace facetrack::apps
