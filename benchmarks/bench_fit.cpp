// Fitting benchmark on labelled images: detects each face once, then fits from the detection
// with the given options, and prints the accuracy (inter-ocular NME) of the initial shape and
// of the fit, per region, and the fit time per face on one thread.
//
//   build/bin/bench_fit --model MODEL [--data ROOT] [--list data/300w-train-dev.txt] [fit options]
//
// The fit options (apps::add_fit_options) and their defaults are the library's, which are
// ft-track's still-image fit: clm+aam; `--method clm` gives the plain CLM.
//
// With --sweep-plot PNG it runs the paper's Fig. 5 instead: the mean error of clm+aam for fixed
// texture weights w = 0, 0.1, ..., 1 and for the adaptive weight (eq. 18), as a table and a plot.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <map>
#include <optional>
#include <sstream>

#include "cli_options.hpp"
#include "facetrack/core/dataset.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/evaluation.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/models/texture_model_training.hpp"
#include "facetrack/track/face_model.hpp"
#include "facetrack/track/image_aligner.hpp"
#include "line_plot.hpp"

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

// A face to fit: a labelled image and the detection matched to its truth.
struct Face {
  const LabelledImage* item;
  FaceDetection detection;
};

// The matched detection of every image that has one. `cache` (optional) is read if it exists,
// else written, so that comparisons of fit options need not run the detector again.
std::vector<Face> matched_faces(const Dataset& dataset, FaceDetector& detector, const std::filesystem::path& cache) {
  std::map<std::string, FaceDetection> cached;  // name -> matched detection
  const bool read_cache = !cache.empty() && std::filesystem::exists(cache);
  if (read_cache) {
    std::ifstream in(cache);
    // name x y width height view neighbours [rotation]: the rotation is absent in older caches.
    for (std::string line; std::getline(in, line);) {
      std::istringstream fields(line);
      std::string name;
      FaceDetection d;
      int view = 0;
      if (!(fields >> name >> d.box.x >> d.box.y >> d.box.width >> d.box.height >> view >> d.neighbours)) continue;
      if (!(fields >> d.rotation)) d.rotation = 0.0;
      d.view = static_cast<FaceDetection::View>(view);
      cached[name] = d;
    }
  }
  std::ofstream cache_out;
  if (!cache.empty() && !read_cache) cache_out.open(cache);
  std::vector<Face> faces;
  for (const auto& item : dataset.items) {
    if (read_cache) {
      const auto it = cached.find(item.name);
      if (it != cached.end()) faces.push_back({&item, it->second});
      continue;
    }
    const std::vector<FaceDetection> detections = detector.detect(item.image);
    const int k = match_detection(detections, item.shape);
    if (k < 0) continue;
    const FaceDetection& d = detections[static_cast<std::size_t>(k)];
    faces.push_back({&item, d});
    if (cache_out)
      cache_out << std::setprecision(10) << item.name << ' ' << d.box.x << ' ' << d.box.y << ' ' << d.box.width << ' '
                << d.box.height << ' ' << static_cast<int>(d.view) << ' ' << d.neighbours << ' ' << d.rotation << '\n';
  }
  return faces;
}

// How the faces are started and fitted, beyond the fit options.
struct RunSettings {
  std::string init_mode = "detector";
  int repeats = 1;
  int hypotheses = 1;
  bool per_image = false;
  bool oracle_template = false;
  bool refine = true;  // also measure the model's landmark refiner after each fit
};

struct Measurement {
  std::vector<double> init_nme, fit_nme, refined_nme;  // refined: with the model's landmark refiner
  std::vector<std::array<double, 5>> init_regions, fit_regions, refined_regions;
  // Sums over the faces: the paper's figure is the RMSE in pixels with the face size.
  double init_rmse = 0.0, fit_rmse = 0.0, inter_ocular = 0.0;
  double fit_seconds = 0.0, start_seconds = 0.0, refine_seconds = 0.0;
  int fits = 0;

  double mean_fit_nme() const {
    double sum = 0.0;
    for (double e : fit_nme) sum += e;
    return fit_nme.empty() ? 0.0 : sum / static_cast<double>(fit_nme.size());
  }
  double faces() const { return static_cast<double>(std::max<std::size_t>(1, fit_nme.size())); }
};

Measurement measure(const FaceModel& model, const std::vector<Face>& faces, const FitOptions& fit_options,
                    const RunSettings& run) {
  const Fitter fitter(model.shape, model.still_image_patches(), &model.texture, &model.texture_regressor, fit_options);
  Measurement m;
  for (const Face& face : faces) {
    const LabelledImage& item = *face.item;
    const auto start_t0 = std::chrono::steady_clock::now();
    ShapeParameters init = run.init_mode == "box" ? model.initialiser.initial(face.detection)
                                                  : initial_estimate(model, item.image, face.detection);
    m.start_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start_t0).count();
    if (run.init_mode == "truth") init = model.shape.project(item.shape);
    if (run.init_mode == "truth-pose")
      init = {Eigen::VectorXd(), align_similarity(model.shape.mean_shape(), item.shape)};
    const Shape2D init_shape = model.shape.instance(init.params, init.pose);
    m.init_nme.push_back(inter_ocular_nme(init_shape, item.shape));
    m.init_regions.push_back(region_errors(init_shape, item.shape));
    // The oracle's per-face fitter, made once per face and outside the timing.
    std::optional<TextureModel> own_texture;
    std::optional<Fitter> own_fitter;
    if (run.oracle_template) {
      own_texture = own_texture_template(model, item);
      own_fitter.emplace(model.shape, model.still_image_patches(), &*own_texture, fit_options);
    }
    const Fitter& face_fitter = own_fitter ? *own_fitter : fitter;
    FitResult best;
    const auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < run.repeats; ++r) {
      const double scales[] = {1.0, 0.9, 1.1, 0.8, 1.2};
      for (int h = 0; h < run.hypotheses; ++h) {
        ShapeParameters start = init;
        start.pose.a *= scales[h];
        start.pose.b *= scales[h];
        FitResult f = face_fitter.fit(item.image, start);
        if (h == 0 || f.confidence > best.confidence) best = f;
      }
    }
    m.fit_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    m.fits += run.repeats;
    m.fit_nme.push_back(inter_ocular_nme(best.shape, item.shape));
    m.fit_regions.push_back(region_errors(best.shape, item.shape));
    if (!model.refiner.empty() && run.refine) {
      const auto r0 = std::chrono::steady_clock::now();
      Shape2D refined;
      for (int r = 0; r < run.repeats; ++r) refined = model.refiner.refine(item.image, best.shape);
      m.refine_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
      m.refined_nme.push_back(inter_ocular_nme(refined, item.shape));
      m.refined_regions.push_back(region_errors(refined, item.shape));
    }
    m.init_rmse += rmse_pixels(init_shape, item.shape);
    m.fit_rmse += rmse_pixels(best.shape, item.shape);
    m.inter_ocular += ibug68::inter_ocular_distance(item.shape);
    if (run.per_image) {
      // The start's pose against the truth's: scale ratio, rotation, and centre offset in
      // units of the truth's scale (x right, y down).
      const SimilarityTransform truth_pose = align_similarity(model.shape.mean_shape(), item.shape);
      const double ts = truth_pose.scale();
      std::printf(
          "%-32s view %d  box %4.0f  init %6.2f%%  fit %6.2f%%  confidence %.3f  iterations %d  start scale %.3f "
          "angle %+.2f offset %+.3f %+.3f\n",
          item.name.c_str(), static_cast<int>(face.detection.view), face.detection.box.width, 100 * m.init_nme.back(),
          100 * m.fit_nme.back(), best.confidence, best.iterations, init.pose.scale() / ts,
          std::atan2(truth_pose.b, truth_pose.a), (init.pose.tx - truth_pose.tx) / ts,
          (init.pose.ty - truth_pose.ty) / ts);
    }
  }
  return m;
}

void print_measurement(const Measurement& m, int images) {
  report("initial", m.init_nme, images, m.init_regions);
  report("fitted", m.fit_nme, images, m.fit_regions);
  if (!m.refined_nme.empty()) report("refined", m.refined_nme, images, m.refined_regions);
  std::printf("RMSE initial %.2f px  fitted %.2f px  (mean inter-ocular distance %.1f px)\n", m.init_rmse / m.faces(),
              m.fit_rmse / m.faces(), m.inter_ocular / m.faces());
  const double start_ms = 1000.0 * m.start_seconds / m.faces();
  const double fit_ms = 1000.0 * m.fit_seconds / std::max(1, m.fits);
  std::printf(
      "start %.2f ms per face (box placement and start regressor), fit %.2f ms per face, total %.2f ms "
      "(one thread, %d fits)\n",
      start_ms, fit_ms, start_ms + fit_ms, m.fits);
  if (!m.refined_nme.empty())
    std::printf("landmark refiner %.3f ms per face (one thread), start, fit and refiner %.2f ms\n",
                1000.0 * m.refine_seconds / std::max(1, m.fits),
                start_ms + fit_ms + 1000.0 * m.refine_seconds / std::max(1, m.fits));
}

// The paper's Fig. 5: clm+aam at fixed w = 0, 0.1, ..., 1 and with the adaptive weight from w1.
void sweep_texture_weight(const FaceModel& model, const std::vector<Face>& faces, FitOptions options,
                          const RunSettings& run, double adaptive_w1, const std::filesystem::path& plot) {
  options.method = FitMethod::ClmAam;
  options.adaptive_texture_weight = false;
  apps::PlotSeries fixed{"fixed w", {}, true};
  std::printf("%-24s %8s %8s\n", "texture weight", "mean %", "RMSE px");
  double lowest = 1e9, highest = 0.0;
  for (int tenth = 0; tenth <= 10; ++tenth) {
    options.texture_weight = tenth / 10.0;
    const Measurement m = measure(model, faces, options, run);
    std::printf("w = %-20.1f %8.2f %8.2f\n", options.texture_weight, 100 * m.mean_fit_nme(), m.fit_rmse / m.faces());
    std::fflush(stdout);
    fixed.points.emplace_back(options.texture_weight, 100 * m.mean_fit_nme());
    lowest = std::min(lowest, 100 * m.mean_fit_nme());
    highest = std::max(highest, 100 * m.mean_fit_nme());
  }
  options.texture_weight = adaptive_w1;
  options.adaptive_texture_weight = true;
  const Measurement adaptive = measure(model, faces, options, run);
  const double adaptive_percent = 100 * adaptive.mean_fit_nme();
  std::printf("adaptive, w1 = %-9.2f %8.2f %8.2f\n", adaptive_w1, adaptive_percent,
              adaptive.fit_rmse / adaptive.faces());
  lowest = std::min(lowest, adaptive_percent);
  highest = std::max(highest, adaptive_percent);

  char label[64];
  std::snprintf(label, sizeof label, "adaptive w (eq. 18), w1 = %.2f", adaptive_w1);
  const apps::PlotSeries adaptive_line{label, {{0.0, adaptive_percent}, {1.0, adaptive_percent}}, false};
  apps::PlotLayout layout;
  layout.title = "Mean error against the texture weight (the paper's Fig. 5)";
  layout.x = {"texture weight w (0 = the plain CLM)", 0.0, 1.0, 0.1, "%.1f"};
  const double step = highest - lowest > 2.0 ? 0.5 : 0.2;
  layout.y = {"mean NME (% of the inter-ocular distance)", std::floor(lowest / step) * step - step,
              std::ceil(highest / step) * step + step, step, "%.1f"};
  layout.legend = apps::LegendCorner::UpperRight;
  apps::write_png(plot, apps::draw_line_plot({fixed, adaptive_line}, layout));
  std::printf("plot written to %s\n", plot.string().c_str());
}

// What bench_fit measures beyond the fit options.
struct BenchOptions {
  std::filesystem::path model, data = apps::shared_data_root(), list = "data/300w-train-dev.txt";
  std::filesystem::path detections_cache, sweep_plot;
  double oracle_texture_variance = 0.0;
  double adaptive_w1 = 0.6;
  RunSettings run;
};

void add_bench_options(CLI::App& app, BenchOptions& bench) {
  RunSettings& run = bench.run;
  app.add_option("--model", bench.model, "Model file")->required();
  app.add_option("--data", bench.data, "The shared data root ($FACETRACK_DATA, else ../shared)")->capture_default_str();
  app.add_option("--list", bench.list, "Image list, relative to --data")->capture_default_str();
  app.add_option("--init", run.init_mode,
                 "Start from the detector box moved by the model's start regressor (detector), the box placement "
                 "alone (box), or (to measure the patch experts alone) from the truth's similarity pose or its full "
                 "projection")
      ->check(CLI::IsMember({"detector", "box", "truth-pose", "truth"}))
      ->capture_default_str();
  app.add_option("--hypotheses", run.hypotheses,
                 "Experimental: fit from 1, 3 or 5 starting scales, keep the most confident")
      ->check(CLI::Range(1, 5))
      ->capture_default_str();
  app.add_option("--detections", bench.detections_cache,
                 "Cache of the matched detections: read if the file exists, else written (saves the detector's "
                 "time when comparing fit options)");
  app.add_flag("--per-image", run.per_image, "Print every image's initial and fitted error");
  app.add_flag_callback(
      "--no-refiner", [&run] { run.refine = false; },
      "Do not measure the model's landmark refiner after each fit (the \"refined\" row and its time)");
  app.add_option("--oracle-texture", bench.oracle_texture_variance,
                 "Experiment, an upper bound and not a result: replace the model's texture model by one trained on "
                 "the very images being fitted, keeping this fraction of the variance (e.g. 0.999; 0: off)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_flag("--oracle-template", run.oracle_template,
               "Experiment, a ceiling and not a result: fit each face with its own true texture as the template "
               "(sampled at the truth in the finest level's frame, no appearance modes), i.e. with perfect "
               "knowledge of its appearance");
  app.add_option("--sweep-plot", bench.sweep_plot,
                 "Run the paper's Fig. 5 instead: clm+aam at w = 0, 0.1, ..., 1 and adaptive, as a table and this PNG");
  app.add_option("--sweep-adaptive-w1", bench.adaptive_w1, "--sweep-plot: w1 of the adaptive weight (the paper's best)")
      ->check(CLI::Range(0.01, 1.0))
      ->capture_default_str();
  app.add_option("--repeats", run.repeats, "Fit each face this many times for the timing")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
}

// How much the texture term could give if its appearance model knew these faces exactly.
void replace_texture_by_oracle(FaceModel& model, const Dataset& dataset, double variance) {
  TextureModelTrainingOptions texture_options;
  texture_options.variance_fraction = variance;
  model.texture = train_texture_model(dataset.items, model.shape, texture_options);
  std::fprintf(stderr, "oracle texture model: %d modes trained on the %zu images being fitted\n",
               model.texture.num_modes(), dataset.items.size());
}

void run_benchmark(const BenchOptions& bench, const FitOptions& fit_options) {
  fit_options.validate();
  if (!bench.sweep_plot.empty()) {
    // Refused before the minutes of fitting, not after.
    const std::filesystem::path folder = bench.sweep_plot.parent_path().empty() ? "." : bench.sweep_plot.parent_path();
    if (!std::filesystem::is_directory(folder))
      throw Error(bench.sweep_plot.string() + ": cannot write (folder does not exist)");
  }
  FaceModel model = FaceModel::load(bench.model);
  const Dataset dataset = load_dataset(DatasetOptions{bench.data / "data" / "300w-train", bench.data / bench.list});
  if (bench.oracle_texture_variance > 0.0) replace_texture_by_oracle(model, dataset, bench.oracle_texture_variance);
  // The aligner is used for its detector only; its own fitter is the plain CLM.
  FitOptions detector_fit_options = fit_options;
  detector_fit_options.method = FitMethod::Clm;
  ImageAligner aligner(model, detector_fit_options);
  const std::vector<Face> faces = matched_faces(dataset, aligner.detector(), bench.detections_cache);
  if (!bench.sweep_plot.empty()) {
    sweep_texture_weight(model, faces, fit_options, bench.run, bench.adaptive_w1, bench.sweep_plot);
  } else {
    print_measurement(measure(model, faces, fit_options, bench.run), static_cast<int>(dataset.items.size()));
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_fit: accuracy and speed of the fitter from detections on labelled images"};
  BenchOptions bench;
  FitOptions fit_options;  // the library's defaults, as ft-track's still-image fit
  add_bench_options(app, bench);
  apps::add_fit_options(*app.add_option_group("Fit options"), fit_options, {"", "", true, true});
  CLI11_PARSE(app, argc, argv);
  try {
    run_benchmark(bench, fit_options);
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_fit: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
