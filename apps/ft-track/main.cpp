// ft-track: finds the 68 landmarks in images (and, from issue 5, tracks them in videos).

#include <omp.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app_common.hpp"
#include "facetrack/drawing.hpp"
#include "facetrack/error.hpp"
#include "facetrack/face_model.hpp"
#include "facetrack/image.hpp"
#include "facetrack/image_aligner.hpp"
#include "facetrack/model_file.hpp"
#include "facetrack/results_csv.hpp"

using namespace facetrack;
namespace fs = std::filesystem;

namespace {

struct ImageJob {
  ImageResult result;
  std::string problem;  // why an image could not be read
  double fit_ms = 0.0;
  double detect_ms = 0.0;
};

void write_overlay(const fs::path& folder, const fs::path& image_path, const ImageAlignment& alignment) {
  cv::Mat bgr = cv::imread(image_path.string(), cv::IMREAD_COLOR);
  if (bgr.empty()) return;
  if (alignment.found) {
    cv::rectangle(bgr, alignment.detection.box, cv::Scalar(255, 160, 0), 1);
    draw_landmarks(bgr, alignment.fit.shape);
  }
  std::vector<std::uint8_t> bytes;
  cv::imencode(".jpg", bgr, bytes);
  write_file_atomically(folder / (image_path.stem().string() + ".overlay.jpg"), bytes);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ft-track: find the 68 iBUG landmarks of the face in each image"};
  fs::path model_path, images, image_root, csv, overlay;
  FitOptions fit_options;
  FaceDetectorOptions detector_options;
  int threads = 1;
  std::string approximation = "gaussian";

  app.add_option("--model", model_path, "Model file from ft-train (default: the shipped models/face68.ftm)");
  app.add_option("--images", images, "A folder of images, an image, or a text file listing images (one per line)")
      ->required();
  app.add_option("--image-root", image_root,
                 "Folder that relative names in an --images list are relative to "
                 "(default: the list's folder)");
  app.add_option("--csv", csv, "Output CSV: file,success,confidence,x_0..x_67,y_0..y_67 (0-based pixels)")->required();
  app.add_option("--overlay", overlay, "Folder to write each image with its landmarks drawn (NAME.overlay.jpg)");
  app.add_option("--threads", threads, "Images processed in parallel")->capture_default_str();
  app.add_option("--windows", fit_options.windows, "Search window per scale, coarse to fine (odd, reference px)")
      ->capture_default_str();
  app.add_option("--rigid-iterations", fit_options.rigid_iterations, "Pose-only steps per scale")
      ->capture_default_str();
  app.add_option("--iterations", fit_options.iterations, "Full steps per scale")->capture_default_str();
  app.add_option("--prior-weight", fit_options.prior_weight, "Weight of the shape prior")->capture_default_str();
  app.add_option("--response", approximation,
                 "Response map approximation: gaussian (the paper's eq. 5) or kde "
                 "(regularised landmark mean-shift)")
      ->check(CLI::IsMember({"gaussian", "kde"}))
      ->capture_default_str();
  app.add_option("--kde-sigma", fit_options.kde_sigma, "Kernel width of the kde approximation (reference px)")
      ->capture_default_str();
  app.add_option("--cascade", detector_options.frontal_cascade, "OpenCV cascade of the frontal face detector")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  return apps::run_tool("ft-track", [&] {
    fit_options.approximation =
        approximation == "kde" ? ResponseApproximation::KdeMeanShift : ResponseApproximation::Gaussian;
    fit_options.validate();
    detector_options.validate();
    if (threads < 1) throw Error("--threads must be at least 1");
    if (model_path.empty()) model_path = default_model_path();
    const FaceModel model = FaceModel::load(model_path);
    const std::vector<fs::path> paths = list_images(images, image_root);
    std::error_code ec;
    if (!overlay.empty()) {
      fs::create_directories(overlay, ec);
      if (!fs::is_directory(overlay, ec)) throw Error(overlay.string() + ": cannot create the overlay folder");
    }

    std::vector<ImageJob> jobs(paths.size());
    apps::Progress progress("images", static_cast<int>(paths.size()));
    int done = 0;
    const auto start = std::chrono::steady_clock::now();
    // Construct one aligner up front so that a bad detector setup fails here, with its message.
    { ImageAligner check(model, fit_options, detector_options); }
#pragma omp parallel num_threads(threads)
    {
      ImageAligner aligner(model, fit_options, detector_options);
#pragma omp for schedule(dynamic)
      for (int i = 0; i < static_cast<int>(paths.size()); ++i) {
        ImageJob& job = jobs[i];
        job.result.file = paths[i].string();
        try {
          const cv::Mat gray = read_gray_image(paths[i]);
          const auto t0 = std::chrono::steady_clock::now();
          const auto detections = aligner.detector().detect(gray);
          const auto t1 = std::chrono::steady_clock::now();
          ImageAlignment alignment;
          if (!detections.empty()) alignment = aligner.align_in_box(gray, detections.front());
          const auto t2 = std::chrono::steady_clock::now();
          job.detect_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
          job.fit_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
          job.result.success = alignment.found;
          if (alignment.found) {
            job.result.confidence = alignment.fit.confidence;
            job.result.shape = alignment.fit.shape;
          }
          if (!overlay.empty()) write_overlay(overlay, paths[i], alignment);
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
    for (const auto& job : jobs) {
      if (!job.problem.empty()) {
        std::fprintf(stderr, "ft-track: warning: %s\n", job.problem.c_str());
        ++unreadable;
      }
      found += job.result.success;
      fit_ms += job.fit_ms;
      detect_ms += job.detect_ms;
      results.push_back(job.result);
    }
    write_image_results_csv(csv, results);
    std::fprintf(stderr,
                 "ft-track: %zu images, face found in %d (%.1f%%), %d unreadable; %.1f s (%d thread%s), detection "
                 "%.1f ms and fit %.2f ms per image\n",
                 paths.size(), found, 100.0 * found / std::max<std::size_t>(1, paths.size()), unreadable, seconds,
                 threads, threads == 1 ? "" : "s", detect_ms / std::max<std::size_t>(1, paths.size()),
                 fit_ms / std::max(1, found));
    return 0;
  });
}
