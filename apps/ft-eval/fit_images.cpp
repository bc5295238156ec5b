#include "fit_images.hpp"

#include <cstdio>
#include <memory>

#include "app_common.hpp"
#include "facetrack/error.hpp"
#include "facetrack/face_model.hpp"
#include "facetrack/image.hpp"
#include "facetrack/image_aligner.hpp"
#include "facetrack/results_csv.hpp"

namespace fs = std::filesystem;

namespace facetrack::eval {

std::vector<CsvEvaluation> fit_and_evaluate(const FitImagesOptions& options, TruthFolder& truth, bool skip_missing) {
  if (options.methods.empty()) throw Error("--method: at least one method is needed");
  std::vector<CsvEvaluation> evaluations(options.methods.size());
  // The truth of every image is found before the (slower) model loading and fitting.
  struct Job {
    fs::path image;
    std::string stem;
    const Shape2D* truth;
  };
  std::vector<Job> jobs;
  for (const fs::path& path : list_images(options.images, options.image_root)) {
    const std::string stem = path.stem().string();
    const Shape2D* shape = truth.find(stem);
    if (shape) {
      jobs.push_back({path, stem, shape});
    } else if (skip_missing) {
      for (auto& evaluation : evaluations) evaluation.skipped.push_back(path.string());
    } else {
      throw Error(path.string() + ": no truth for this image: " + truth.pts_path(stem).string() +
                  " not found (--skip-missing leaves such images out)");
    }
  }
  if (jobs.empty()) throw Error(options.images.string() + ": no image has a truth file");

  const fs::path model_path = options.model.empty() ? default_model_path() : options.model;
  const FaceModel model = FaceModel::load(model_path);
  std::fprintf(stderr, "ft-eval: model %s\n", model_path.string().c_str());
  const ProfileRefitOptions profile_refit =
      apps::profile_refit_options(model, options.profile_views, options.profile_yaw, options.landmarks_3d);
  std::vector<std::unique_ptr<ImageAligner>> aligners;
  for (FitMethod method : options.methods) {
    FitOptions fit = options.fit;
    fit.method = method;
    aligners.push_back(std::make_unique<ImageAligner>(model, fit, FaceDetectorOptions{}, profile_refit));
  }

  apps::Progress progress("fitting images", static_cast<int>(jobs.size()));
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const cv::Mat gray = read_gray_image(jobs[i].image);  // throws Error naming the file
    // One detection for all methods: the comparison is of the fits alone.
    const std::vector<FaceDetection> detections = aligners.front()->detector().detect(gray);
    for (std::size_t m = 0; m < aligners.size(); ++m) {
      ImageResult result;
      result.file = jobs[i].image.string();
      const ImageAlignment alignment = aligners[m]->align_detections(gray, detections);
      result.success = alignment.found;
      if (alignment.found) {
        result.shape = alignment.fit.shape;
        result.confidence = alignment.fit.confidence;
      }
      evaluations[m].images.push_back(measure_result(result, jobs[i].stem, *jobs[i].truth));
    }
    progress.update(static_cast<int>(i + 1));
  }
  progress.finish();
  return evaluations;
}

}  // namespace facetrack::eval
