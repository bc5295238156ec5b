// ft-eval: measures per-image landmark results (results CSV files, facetrack/core/results_csv.hpp)
// against the true iBUG landmarks, and compares several tools on the images all of them found.
// With --images it also fits the images itself, once per --method, each choosing its box as
// ft-track does, so that methods are compared on the same model and images (fit_images.hpp).

#include <CLI/CLI.hpp>
#include <cstdio>

#include "app_common.hpp"
#include "ced_plot.hpp"
#include "evaluate.hpp"
#include "facetrack/core/error.hpp"
#include "fit_images.hpp"
#include "line_plot.hpp"
#include "report.hpp"

namespace fs = std::filesystem;
using namespace facetrack;
using namespace facetrack::eval;

namespace {

struct Options {
  fs::path truth;
  std::vector<fs::path> csvs;
  FitImagesOptions fitting;  // used when fitting.images is set
  fs::path plot;
  fs::path per_image;
  double threshold = kDefaultFailureThreshold;
  bool skip_missing = false;
};

void print_legend(const Options& options) {
  const std::string t = percent_label(options.threshold);
  std::printf("truth: %s\n", options.truth.string().c_str());
  std::printf(
      "NME: mean point-to-point error over the 68 points / distance of the true outer eye corners, in %%;\n"
      "failed: NME > %s or no face found; AUC: area under the cumulative error distribution up to %s;\n"
      "regions: mean NME of their points; RMSE: root mean square point error in pixels; IOD: face size in pixels.\n",
      t.c_str(), t.c_str());
}

void print_section(const std::string& title, const std::vector<std::string>& labels,
                   const std::vector<std::vector<ImageEvaluation>>& image_sets, double threshold) {
  std::vector<Statistics> rows;
  for (const auto& images : image_sets) rows.push_back(statistics(images, threshold));
  std::printf("\n%s\n", title.c_str());
  print_statistics_table(stdout, labels, rows, threshold);
}

void print_all_rows(const std::vector<std::string>& labels, const std::vector<CsvEvaluation>& evaluations,
                    double threshold) {
  std::vector<std::vector<ImageEvaluation>> sets;
  for (const auto& evaluation : evaluations) sets.push_back(evaluation.images);
  print_section("All rows of each source (a CSV or a fit)", labels, sets, threshold);
  for (std::size_t i = 0; i < evaluations.size(); ++i)
    if (!evaluations[i].skipped.empty())
      std::printf("(%s: %zu rows without a truth file left out, --skip-missing)\n", labels[i].c_str(),
                  evaluations[i].skipped.size());
}

// The same statistics on the images every CSV found: the like-for-like comparison of accuracy.
void print_common_subset(const std::vector<std::string>& labels, const std::vector<CsvEvaluation>& evaluations,
                         double threshold) {
  const std::set<std::string> common = found_by_all(evaluations);
  const std::string title = "Common subset: the " + std::to_string(common.size()) + " images found by every source";
  if (common.empty()) {
    std::printf("\n%s (none, so no comparison)\n", title.c_str());
    return;
  }
  std::vector<std::vector<ImageEvaluation>> sets;
  for (const auto& evaluation : evaluations) sets.push_back(restricted_to(evaluation.images, common));
  print_section(title, labels, sets, threshold);
}

void write_plot(const fs::path& path, const std::vector<std::string>& labels,
                const std::vector<CsvEvaluation>& evaluations, double threshold) {
  std::vector<PlotCurve> curves;
  for (std::size_t i = 0; i < evaluations.size(); ++i) {
    const ImageErrors errors = errors_of(evaluations[i].images);
    curves.push_back(
        {labels[i], cumulative_error_curve(errors, threshold, 400), summarise_errors(errors, threshold).auc});
  }
  apps::write_png(path, draw_ced_plot(curves, threshold));
  std::printf("\ncumulative error curves written to %s\n", path.string().c_str());
}

int evaluate(const Options& options) {
  if (!(options.threshold > 0 && options.threshold < 1))
    throw apps::UsageError("--threshold " + std::to_string(options.threshold) +
                           ": must be a fraction of the inter-ocular distance between 0 and 1 (e.g. 0.08)");
  if (options.csvs.empty() && options.fitting.images.empty())
    throw apps::UsageError("nothing to evaluate: give results CSVs (--csv) and/or images to fit (--images)");
  TruthFolder truth(options.truth);
  std::vector<apps::NamedFile> inputs{{"--model", options.fitting.model},
                                      {"--images", options.fitting.images},
                                      {"--landmarks-3d", options.fitting.landmarks_3d}};
  for (const auto& csv : options.csvs) inputs.push_back({"--csv", csv});
  std::error_code ec;
  for (const auto& output : {options.plot, options.per_image}) {  // an existing truth file of that name
    const fs::path truth_file = options.truth / output.filename();
    if (!output.empty() && fs::exists(truth_file, ec)) inputs.push_back({"--truth", truth_file});
  }
  apps::check_outputs(inputs, {{"--plot", options.plot}, {"--per-image", options.per_image}});
  std::vector<CsvEvaluation> evaluations;
  for (const auto& csv : options.csvs) evaluations.push_back(evaluate_csv(csv, truth, options.skip_missing));
  std::vector<std::string> labels = display_labels(options.csvs);
  if (!options.fitting.images.empty()) {
    for (auto& fitted : fit_and_evaluate(options.fitting, truth, options.skip_missing)) {
      evaluations.push_back(std::move(fitted.evaluation));
      labels.push_back(fitted.label);
    }
  }

  print_legend(options);
  print_all_rows(labels, evaluations, options.threshold);
  print_common_subset(labels, evaluations, options.threshold);
  if (!options.per_image.empty()) {
    write_per_image_csv(options.per_image, labels, evaluations);
    std::printf("\nper-image errors written to %s\n", options.per_image.string().c_str());
  }
  if (!options.plot.empty()) write_plot(options.plot, labels, evaluations, options.threshold);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ft-eval: inter-ocular NME, failure rate and AUC of landmark results CSVs against iBUG .pts truth"};
  Options options;
  app.add_option("--truth", options.truth, "Folder of STEM.pts truth files, matched to each row's file stem")
      ->required();
  app.add_option("--csv", options.csvs, "Results CSV files (file,success,confidence,x_0..x_67,y_0..y_67)")
      ->expected(1, -1);
  FitImagesOptions& fitting = options.fitting;
  app.add_option("--images", fitting.images,
                 "Also fit these images (a folder, an image, or a list file) with each --method and evaluate the "
                 "fits; each method chooses its detector box as ft-track does");
  app.add_option("--image-root", fitting.image_root,
                 "Folder that relative names in an --images list are relative to (default: the list's)");
  app.add_option("--model", fitting.model, "Model for --images (default: the shipped models/face68.ftm)");
  apps::add_choice_list_option(app, "--method", fitting.methods,
                               "Fitting methods for --images, one row each: clm (patch experts and shape prior) "
                               "and/or clm+aam (plus the texture term, eq. 8)");
  apps::add_fit_options(*app.add_option_group("Fitting --images (advanced)", "Each --method's fit of every image"),
                        fitting.fit, {"", "--images", false});
  app.add_option("--landmarks-3d", fitting.landmarks_3d,
                 "--images: 3D landmarks of a mean head instead of the model's own, for choosing the profile views "
                 "(as ft-track)");
  app.add_option("--threads", fitting.threads, "--images: images fitted in parallel")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  bool no_profile_views = false;
  app.add_flag("--no-profile-views", no_profile_views, "--images: use the frontal patch experts only");
  bool no_refiner = false;
  app.add_flag("--no-refiner", no_refiner,
               "--images: only the fits, not also the fits refined by the model's landmark refiner");
  app.add_flag("!--no-fine-texture-step", fitting.fine_texture_step.enabled,
               "--images: end each fit with the texture regressor's step, not also the model's fine texture "
               "regressor's level (as ft-track --no-fine-texture-step)");
  app.add_flag("!--no-response-map-step", fitting.response_map_step.enabled,
               "--images: end each fit without the model's response maps' regressor (as ft-track "
               "--no-response-map-step)");
  app.add_flag("!--no-mirrored-fit", fitting.mirrored_fit.enabled,
               "--images: fit each photo once, not also flipped left to right with the two fits averaged (as "
               "ft-track --no-mirrored-fit)");
  app.add_option("--plot", options.plot, "Write the cumulative error curves of all CSVs to this PNG");
  app.add_option("--per-image", options.per_image, "Write every row's errors to this CSV");
  app.add_option("--threshold", options.threshold, "Failure threshold, as a fraction of the inter-ocular distance")
      ->capture_default_str();
  app.add_flag("--skip-missing", options.skip_missing, "Leave out rows without a truth file (default: error)");
  apps::add_config_option(app);
  return apps::run_tool("ft-eval", app, argc, argv, [&] {
    fitting.profile_views = !no_profile_views;
    fitting.refine = !no_refiner;
    apps::validate_usage(fitting.fit);
    return evaluate(options);
  });
}
