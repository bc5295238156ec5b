// Shape model benchmark: trains on the fit split, reconstructs the held-out dev shapes, and
// prints the reconstruction error as a fraction of the inter-ocular distance.
//
//   build/bin/bench_shape_model [DATA_ROOT]      (default $FACETRACK_DATA or ../shared)

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "cli_options.hpp"
#include "facetrack/core/dataset.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/models/shape_model_training.hpp"

using namespace facetrack;

int main(int argc, char** argv) {
  CLI::App app{"bench_shape_model: shape model reconstruction error of the held-out dev shapes"};
  std::filesystem::path root = apps::shared_data_root();
  app.add_option("data", root, "The shared data root ($FACETRACK_DATA, else ../shared)")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    auto load = [&](const char* list) {
      DatasetOptions options{root / "data" / "300w-train", root / "data" / list};
      options.load_images = false;
      std::vector<Shape2D> shapes;
      for (const auto& item : load_dataset(options).items) shapes.push_back(item.shape);
      return shapes;
    };
    const auto fit = load("300w-train-fit.txt");
    const auto dev = load("300w-train-dev.txt");
    for (double fraction : {0.90, 0.95, 0.97, 0.98, 0.99}) {
      ShapeModelTrainingOptions options;
      options.variance_fraction = fraction;
      const auto t0 = std::chrono::steady_clock::now();
      const ShapeModel model = train_shape_model(fit, options);
      const double train_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      std::vector<double> errors;
      for (const auto& s : dev) {
        const ShapeParameters p = model.project(s);
        errors.push_back(mean_point_error(model.instance(model.clamp(p.params), p.pose), s) /
                         ibug68::inter_ocular_distance(s));
      }
      std::sort(errors.begin(), errors.end());
      double mean = 0;
      for (double e : errors) mean += e;
      mean /= static_cast<double>(errors.size());
      std::printf(
          "variance %.2f: %2d modes, dev reconstruction error mean %.2f%% median %.2f%% max %.2f%% of IOD "
          "(%zu fit shapes + mirrors, %zu dev shapes, trained in %.0f ms)\n",
          fraction, model.num_modes(), 100 * mean, 100 * errors[errors.size() / 2], 100 * errors.back(), fit.size(),
          dev.size(), train_ms);
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_shape_model: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
