#include "fit_images.hpp"

#include <cstdio>
#include <memory>

#include "app_common.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/image.hpp"
#include "facetrack/core/results_csv.hpp"
#include "facetrack/track/face_model.hpp"
#include "facetrack/track/image_aligner.hpp"

namespace fs = std::filesystem;

namespace facetrack::eval {

std::vector<FitEvaluation> fit_and_evaluate(const FitImagesOptions& options, TruthFolder& truth, bool skip_missing) {
  if (options.methods.empty()) throw apps::UsageError("--method: at least one method is needed");
  // The truth of every image is found before the (slower) model loading and fitting.
  struct Job {
    fs::path image;
    std::string stem;
    const Shape2D* truth;
  };
  std::vector<Job> jobs;
  std::vector<std::string> skipped;
  for (const fs::path& path : list_images(options.images, options.image_root)) {
    const std::string stem = path.stem().string();
    const Shape2D* shape = truth.find(stem);
    if (shape) {
      jobs.push_back({path, stem, shape});
    } else if (skip_missing) {
      skipped.push_back(path.string());
    } else {
      throw Error(path.string() + ": no truth for this image: " + truth.pts_path(stem).string() +
                  " not found (--skip-missing leaves such images out)");
    }
  }
  if (jobs.empty()) throw Error(options.images.string() + ": no image has a truth file");

  const fs::path model_path = options.model.empty() ? default_model_path() : options.model;
  const FaceModel model = FaceModel::load(model_path);
  std::fprintf(stderr, "ft-eval: model %s\n", model_path.string().c_str());
  const bool refined_rows = options.refine && !model.refiner.empty();
  const ProfileRefitOptions profile_refit =
      apps::profile_refit_options(model, options.profile_views, options.profile_yaw, options.landmarks_3d);
  // One aligner per method; each thread has its own set (the detector keeps scratch buffers).
  const auto make_aligners = [&] {
    std::vector<std::unique_ptr<ImageAligner>> aligners;
    for (FitMethod method : options.methods) {
      FitOptions fit = options.fit;
      fit.method = method;
      RefinementOptions refinement;
      refinement.enabled = refined_rows;
      aligners.push_back(std::make_unique<ImageAligner>(model, fit, FaceDetectorOptions{}, profile_refit, refinement,
                                                        options.mirrored_fit, options.fine_texture_step,
                                                        options.response_map_step));
    }
    return aligners;
  };
  make_aligners();  // a bad detector setup fails here, outside the parallel region

  // results[m][i]: method m on image i, filled in any order; problems[i]: why image i failed.
  // With refined rows, results[2m] is the fit alone and results[2m + 1] the refined fit.
  const std::size_t rows_per_method = refined_rows ? 2 : 1;
  std::vector<std::vector<ImageEvaluation>> results(options.methods.size() * rows_per_method,
                                                    std::vector<ImageEvaluation>(jobs.size()));
  std::vector<std::string> problems(jobs.size());
  apps::Progress progress("fitting images", static_cast<int>(jobs.size()));
  int done = 0;
#pragma omp parallel num_threads(options.threads)
  {
    const std::vector<std::unique_ptr<ImageAligner>> aligners = make_aligners();
#pragma omp for schedule(dynamic)
    for (int i = 0; i < static_cast<int>(jobs.size()); ++i) {
      const Job& job = jobs[static_cast<std::size_t>(i)];
      try {
        const cv::Mat gray = read_gray_image(job.image);  // throws Error naming the file
        // Each method chooses its own box: which one depends on how sure its fit is of a face
        // (fit_detected_face).
        for (std::size_t m = 0; m < aligners.size(); ++m) {
          const ImageAlignment alignment = aligners[m]->align(gray);
          for (std::size_t r = 0; r < rows_per_method; ++r) {
            ImageResult result;
            result.file = job.image.string();
            result.success = alignment.found;
            if (alignment.found) {
              result.shape = r == 0 ? alignment.fitted_shape : alignment.fit.shape;
              result.confidence = alignment.fit.confidence;
            }
            results[m * rows_per_method + r][static_cast<std::size_t>(i)] =
                measure_result(result, job.stem, *job.truth);
          }
        }
      } catch (const Error& e) {
        problems[static_cast<std::size_t>(i)] = e.what();
      }
#pragma omp critical
      progress.update(++done);
    }
  }
  progress.finish();
  for (const std::string& problem : problems)
    if (!problem.empty()) throw Error(problem);  // the first bad image in the list's order
  std::vector<FitEvaluation> out;
  for (std::size_t k = 0; k < results.size(); ++k) {
    const std::string method = to_string(options.methods[k / rows_per_method]);
    FitEvaluation evaluation;
    evaluation.label = "fit:" + method + (k % rows_per_method == 1 ? "+refiner" : "");
    evaluation.evaluation.images = std::move(results[k]);
    evaluation.evaluation.skipped = skipped;
    out.push_back(std::move(evaluation));
  }
  return out;
}

}  // namespace facetrack::eval
