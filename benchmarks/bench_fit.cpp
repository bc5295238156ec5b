// Fitting benchmark on labelled images: detects each face once, then fits from the detection
// with the given options, and prints the accuracy (inter-ocular NME) of the initial shape and
// of the fit, per region, and the fit time per face on one thread.
//
//   build/bin/bench_fit --model MODEL [--data ROOT] [--list data/300w-train-dev.txt] [fit options]

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <map>
#include <optional>

#include "facetrack/dataset.hpp"
#include "facetrack/error.hpp"
#include "facetrack/evaluation.hpp"
#include "facetrack/face_model.hpp"
#include "facetrack/image_aligner.hpp"
#include "facetrack/landmarks.hpp"
#include "facetrack/texture_model_training.hpp"

using namespace facetrack;

namespace {

void report(const char* label, const std::vector<double>& nme, int images,
            const std::vector<std::array<double, 5>>& regions) {
  std::vector<double> sorted = nme;
  std::sort(sorted.begin(), sorted.end());
  double mean = 0;
  for (double e : sorted) mean += e;
  mean /= std::max<std::size_t>(1, sorted.size());
  const auto failures = std::count_if(sorted.begin(), sorted.end(), [](double e) { return e > 0.08; });
  std::array<double, 5> region_mean{};
  for (const auto& r : regions)
    for (int k = 0; k < 5; ++k) region_mean[k] += r[k] / std::max<std::size_t>(1, regions.size());
  std::printf(
      "%-10s found %3zu/%d  NME mean %5.2f%%  median %5.2f%%  >8%%: %3ld  | jaw %5.2f brows %5.2f nose %5.2f eyes "
      "%5.2f lips %5.2f\n",
      label, sorted.size(), images, 100 * mean, sorted.empty() ? 0.0 : 100 * sorted[sorted.size() / 2],
      static_cast<long>(failures), 100 * region_mean[0], 100 * region_mean[1], 100 * region_mean[2],
      100 * region_mean[3], 100 * region_mean[4]);
}

std::array<double, 5> region_errors(const Shape2D& estimate, const Shape2D& truth) {
  const ibug68::Region regions[5] = {
      {"jaw", 0, 17}, {"brows", 17, 27}, {"nose", 27, 36}, {"eyes", 36, 48}, {"lips", 48, 68}};
  std::array<double, 5> out{};
  for (int k = 0; k < 5; ++k) out[k] = region_nme(estimate, truth, regions[k]);
  return out;
}

// The face's own texture at its true landmarks, sampled as the fitter samples it (from the image
// warped into the finest patch frame), as a texture model with that mean and no modes.
TextureModel own_texture_template(const FaceModel& model, const LabelledImage& item) {
  const ReferenceFrame& frame = model.patches.scale(model.patches.num_scales() - 1).frame;
  const SimilarityTransform to_frame = frame.image_to_frame(model.shape.project(item.shape).pose);
  const Eigen::VectorXf own = model.texture.sample(frame.warp(item.image, to_frame), to_frame.apply(item.shape));
  const TextureModel& t = model.texture;
  return TextureModel(t.warp(), t.mask_pixels(), own, Eigen::MatrixXf(own.size(), 0), Eigen::VectorXf());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_fit: accuracy and speed of the fitter from detections on labelled images"};
  std::filesystem::path model_path, data = "../shared", list = "data/300w-train-dev.txt";
  FitOptions fit_options;
  std::string approximation = "gaussian", final_approximation = "gaussian";
  int repeats = 1;
  bool per_image = false;
  int hypotheses = 1;
  std::string init_mode = "detector";
  double oracle_texture_variance = 0.0;
  bool oracle_template = false;
  std::string method = "clm", texture_scaling = "trace";
  app.add_option("--model", model_path, "Model file")->required();
  app.add_option("--data", data, "The shared data root")->capture_default_str();
  app.add_option("--list", list, "Image list, relative to --data")->capture_default_str();
  app.add_option("--windows", fit_options.windows)->capture_default_str();
  app.add_option("--rigid-iterations", fit_options.rigid_iterations)->capture_default_str();
  app.add_option("--iterations", fit_options.iterations)->capture_default_str();
  app.add_option("--prior-weight", fit_options.prior_weight)->capture_default_str();
  app.add_option("--covariance-floor", fit_options.covariance_floor)->capture_default_str();
  app.add_option("--kde-sigma", fit_options.kde_sigma)->capture_default_str();
  app.add_option("--temperatures", fit_options.temperatures)->capture_default_str();
  app.add_option("--method", method, "The objective: the plain CLM, or CLM plus the AAM texture term")
      ->check(CLI::IsMember({"clm", "clm+aam"}))
      ->capture_default_str();
  app.add_option("--texture-weight", fit_options.texture_weight, "w of eq. 8 (w1 with --adaptive)")
      ->capture_default_str();
  app.add_flag("--adaptive", fit_options.adaptive_texture_weight, "Adapt the texture weight by eq. 18");
  app.add_option("--weight-updates", fit_options.texture_weight_update_iterations,
                 "Adaptive weight: stop updating after this many texture steps (0: never)")
      ->capture_default_str();
  app.add_option("--texture-scaling", texture_scaling, "How K is chosen at the initial estimate")
      ->check(CLI::IsMember({"trace", "cost"}))
      ->capture_default_str();
  app.add_option("--texture-scale-factor", fit_options.texture_scale_factor, "A factor on K")->capture_default_str();
  app.add_option("--texture-levels", fit_options.texture_levels, "Finest levels that use the texture (0: all)")
      ->capture_default_str();
  app.add_option("--texture-modes", fit_options.texture_modes, "Appearance modes projected out (0: all)")
      ->capture_default_str();
  app.add_option("--texture-blur", fit_options.texture_blur, "Gaussian sigma on the texture's image (0: none)")
      ->capture_default_str();
  app.add_option("--response", approximation)->check(CLI::IsMember({"gaussian", "kde"}))->capture_default_str();
  app.add_option("--init", init_mode,
                 "Start from the detector box moved by the model's start regressor (detector), the box placement "
                 "alone (box), or (to measure the patch experts alone) from the truth's similarity pose or its full "
                 "projection")
      ->check(CLI::IsMember({"detector", "box", "truth-pose", "truth"}))
      ->capture_default_str();
  app.add_option("--hypotheses", hypotheses,
                 "Experimental: fit from 1, 3 or 5 starting scales, keep the most confident")
      ->capture_default_str();
  std::filesystem::path detections_cache;
  app.add_option("--detections", detections_cache,
                 "Cache of the matched detections: read if the file exists, else written (saves the detector's "
                 "time when comparing fit options)");
  app.add_flag("--per-image", per_image, "Print every image's initial and fitted error");
  app.add_option("--final-response", final_approximation)
      ->check(CLI::IsMember({"gaussian", "kde"}))
      ->capture_default_str();
  app.add_option("--oracle-texture", oracle_texture_variance,
                 "Experiment, an upper bound and not a result: replace the model's texture model by one trained on "
                 "the very images being fitted, keeping this fraction of the variance (e.g. 0.999; 0: off)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_flag("--oracle-template", oracle_template,
               "Experiment, a ceiling and not a result: fit each face with its own true texture as the template "
               "(sampled at the truth in the finest level's frame, no appearance modes), i.e. with perfect "
               "knowledge of its appearance");
  app.add_option("--repeats", repeats, "Fit each face this many times for the timing")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    fit_options.approximation =
        approximation == "kde" ? ResponseApproximation::KdeMeanShift : ResponseApproximation::Gaussian;
    fit_options.final_approximation =
        final_approximation == "kde" ? ResponseApproximation::KdeMeanShift : ResponseApproximation::Gaussian;
    fit_options.method = method == "clm+aam" ? FitMethod::ClmAam : FitMethod::Clm;
    fit_options.texture_scaling = texture_scaling == "cost" ? TextureScaling::CostRatio : TextureScaling::HessianTrace;
    FaceModel model = FaceModel::load(model_path);
    DatasetOptions options{data / "data" / "300w-train", data / list};
    const Dataset dataset = load_dataset(options);
    if (oracle_texture_variance > 0.0) {
      // How much the texture term could give if its appearance model knew these faces exactly.
      TextureModelTrainingOptions texture_options;
      texture_options.variance_fraction = oracle_texture_variance;
      model.texture = train_texture_model(dataset.items, model.shape, texture_options);
      std::fprintf(stderr, "oracle texture model: %d modes trained on the %zu images being fitted\n",
                   model.texture.num_modes(), dataset.items.size());
    }
    // The aligner is used for its detector only; its own fitter is the plain CLM.
    FitOptions detector_fit_options = fit_options;
    detector_fit_options.method = FitMethod::Clm;
    ImageAligner aligner(model, detector_fit_options);
    const Fitter fitter(model.shape, model.patches, &model.texture, fit_options);
    std::vector<double> init_nme, fit_nme;
    std::vector<std::array<double, 5>> init_regions, fit_regions;
    // The paper's figure: RMSE in pixels, with the face size (the truth's inter-ocular distance).
    double init_rmse = 0.0, fit_rmse = 0.0, inter_ocular = 0.0;
    double fit_seconds = 0.0, start_seconds = 0.0;
    int fits = 0;
    // name -> matched detection (box and view), or absent when none matched.
    std::map<std::string, FaceDetection> cached;
    const bool read_cache = !detections_cache.empty() && std::filesystem::exists(detections_cache);
    if (read_cache) {
      std::ifstream in(detections_cache);
      std::string name;
      FaceDetection d;
      int view = 0;
      while (in >> name >> d.box.x >> d.box.y >> d.box.width >> d.box.height >> view >> d.neighbours) {
        d.view = static_cast<FaceDetection::View>(view);
        cached[name] = d;
      }
    }
    std::ofstream cache_out;
    if (!detections_cache.empty() && !read_cache) cache_out.open(detections_cache);
    for (const auto& item : dataset.items) {
      std::vector<FaceDetection> detections;
      int k = -1;
      if (read_cache) {
        const auto it = cached.find(item.name);
        if (it != cached.end()) {
          detections.push_back(it->second);
          k = 0;
        }
      } else {
        detections = aligner.detector().detect(item.image);
        k = match_detection(detections, item.shape);
        if (k >= 0 && cache_out)
          cache_out << std::setprecision(10) << item.name << ' ' << detections[k].box.x << ' ' << detections[k].box.y
                    << ' ' << detections[k].box.width << ' ' << detections[k].box.height << ' '
                    << static_cast<int>(detections[k].view) << ' ' << detections[k].neighbours << '\n';
      }
      if (k < 0) continue;
      const auto start_t0 = std::chrono::steady_clock::now();
      ShapeParameters init = init_mode == "box" ? model.initialiser.initial(detections[k])
                                                : initial_estimate(model, item.image, detections[k]);
      start_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start_t0).count();
      if (init_mode == "truth") init = model.shape.project(item.shape);
      if (init_mode == "truth-pose") init = {Eigen::VectorXd(), align_similarity(model.shape.mean_shape(), item.shape)};
      const Shape2D init_shape = model.shape.instance(init.params, init.pose);
      init_nme.push_back(inter_ocular_nme(init_shape, item.shape));
      init_regions.push_back(region_errors(init_shape, item.shape));
      ImageAlignment a;
      const auto t0 = std::chrono::steady_clock::now();
      for (int r = 0; r < repeats; ++r) {
        const double scales[] = {1.0, 0.9, 1.1, 0.8, 1.2};
        for (int h = 0; h < hypotheses; ++h) {
          ShapeParameters start = init;
          start.pose.a *= scales[h];
          start.pose.b *= scales[h];
          std::optional<TextureModel> own_texture;
          std::optional<Fitter> own_fitter;
          if (oracle_template) {
            own_texture = own_texture_template(model, item);
            own_fitter.emplace(model.shape, model.patches, &*own_texture, fit_options);
          }
          FitResult f = own_fitter ? own_fitter->fit(item.image, start) : fitter.fit(item.image, start);
          if (h == 0 || f.confidence > a.fit.confidence) a.fit = f;
        }
      }
      fit_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      fits += repeats;
      fit_nme.push_back(inter_ocular_nme(a.fit.shape, item.shape));
      fit_regions.push_back(region_errors(a.fit.shape, item.shape));
      init_rmse += rmse_pixels(init_shape, item.shape);
      fit_rmse += rmse_pixels(a.fit.shape, item.shape);
      inter_ocular += ibug68::inter_ocular_distance(item.shape);
      if (per_image) {
        // The start's pose against the truth's: scale ratio, rotation, and centre offset in
        // units of the truth's scale (x right, y down).
        const SimilarityTransform truth_pose = align_similarity(model.shape.mean_shape(), item.shape);
        const double ts = truth_pose.scale();
        std::printf(
            "%-32s view %d  box %4.0f  init %6.2f%%  fit %6.2f%%  confidence %.3f  iterations %d  start scale %.3f "
            "angle %+.2f offset %+.3f %+.3f\n",
            item.name.c_str(), static_cast<int>(detections[k].view), detections[k].box.width, 100 * init_nme.back(),
            100 * fit_nme.back(), a.fit.confidence, a.fit.iterations, init.pose.scale() / ts,
            std::atan2(truth_pose.b, truth_pose.a), (init.pose.tx - truth_pose.tx) / ts,
            (init.pose.ty - truth_pose.ty) / ts);
      }
    }
    const int images = static_cast<int>(dataset.items.size());
    report("initial", init_nme, images, init_regions);
    report("fitted", fit_nme, images, fit_regions);
    const double found = static_cast<double>(std::max<std::size_t>(1, fit_nme.size()));
    std::printf("RMSE initial %.2f px  fitted %.2f px  (mean inter-ocular distance %.1f px)\n", init_rmse / found,
                fit_rmse / found, inter_ocular / found);
    std::printf(
        "start %.2f ms per face (box placement and start regressor), fit %.2f ms per face, total %.2f ms "
        "(one thread, %d fits)\n",
        1000.0 * start_seconds / found, 1000.0 * fit_seconds / std::max(1, fits),
        1000.0 * (start_seconds / found + fit_seconds / std::max(1, fits)), fits);
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_fit: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
