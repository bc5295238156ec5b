#include "cli_options.hpp"

#include <cstdlib>
#include <filesystem>

namespace facetrack::apps {

std::filesystem::path shared_data_root() {
  const char* env = std::getenv("FACETRACK_DATA");
  return env && *env ? std::filesystem::path(env) : std::filesystem::path("../shared");
}

namespace {

// A help line: "<what>: text", or the text alone. Texts start with an English word, capitalised
// alone and in lower case after the prefix ("KDE ..." stays as it is).
class HelpText {
 public:
  explicit HelpText(const std::string& what) : prefix_(what.empty() ? std::string() : what + ": ") {}
  std::string operator()(std::string text) const {
    const auto lower = [](char c) { return c >= 'a' && c <= 'z'; };
    if (text.size() > 1 && (lower(text[1]) || text[1] == ' ')) {
      if (prefix_.empty() && lower(text[0])) text[0] = static_cast<char>(text[0] - 'a' + 'A');
      if (!prefix_.empty() && text[0] >= 'A' && text[0] <= 'Z') text[0] = static_cast<char>(text[0] - 'A' + 'a');
    }
    return prefix_ + text;
  }

 private:
  std::string prefix_;
};

void add_experiment_options(CLI::App& app, FitOptions& fit, const std::string& p, const HelpText& help) {
  add_choice_option(app, "--" + p + "final-response", fit.final_approximation,
                    help("the response map approximation of the last (finest) level"));
  app.add_option("--" + p + "covariance-floor", fit.covariance_floor,
                 help("gaussian responses: added to every covariance (px^2)"))
      ->capture_default_str();
  app.add_option("--" + p + "kde-sigma", fit.kde_sigma, help("KDE responses: the kernel's standard deviation (px)"))
      ->capture_default_str();
  app.add_option("--" + p + "temperatures", fit.temperatures,
                 help("response map temperature per level, coarse to fine (above 1 flattens; the last repeats)"))
      ->capture_default_str();
  add_choice_option(app, "--" + p + "texture-scaling", fit.texture_scaling,
                    help("how K of eq. 8 is chosen at the initial estimate: trace (of the Hessians) or cost (ratio)"));
  app.add_option("--" + p + "texture-scale-factor", fit.texture_scale_factor, help("a factor on K"))
      ->capture_default_str();
  app.add_option("--" + p + "texture-weight-updates", fit.texture_weight_update_iterations,
                 help("adaptive weight: stop updating it after this many texture steps (0: never)"))
      ->capture_default_str();
  app.add_option("--" + p + "texture-levels", fit.texture_levels, help("finest levels that use the texture (0: all)"))
      ->capture_default_str();
  app.add_option("--" + p + "texture-modes", fit.texture_modes,
                 help("project-out step: appearance modes projected out (0: all)"))
      ->capture_default_str();
  app.add_option("--" + p + "texture-blur", fit.texture_blur,
                 help("Gaussian sigma on the texture's image (level-frame px, 0: none)"))
      ->capture_default_str();
}

}  // namespace

void add_fit_options(CLI::App& app, FitOptions& fit, const FitOptionNames& names) {
  const std::string& p = names.prefix;
  const HelpText help(names.what);
  if (names.method)
    add_choice_option(
        app, "--" + p + "method", fit.method,
        help("the objective: clm (patch experts and shape prior) or clm+aam (plus the texture term, eq. 8)"));
  app.add_option("--" + p + "texture-weight", fit.texture_weight,
                 help("the texture's weight w of eq. 8 for clm+aam (w1 with --" + p + "adaptive-weight)"))
      ->capture_default_str();
  add_choice_option(
      app, "--" + p + "texture-descent", fit.texture_descent,
      help("the texture step of clm+aam: learned (the model's texture regressor), project-out (the paper's "
           "eq. 14), or auto (learned when the model has a regressor)"));
  app.add_flag("--" + p + "adaptive-weight", fit.adaptive_texture_weight,
               help("adapt w per iteration by eq. 18 (clm+aam)"));
  app.add_option("--" + p + "windows", fit.windows,
                 help("search window per patch scale, coarse to fine (odd, reference-frame pixels; one level each)"))
      ->capture_default_str();
  app.add_option("--" + p + "rigid-iterations", fit.rigid_iterations, help("pose-only steps per level"))
      ->capture_default_str();
  app.add_option("--" + p + "iterations", fit.iterations, help("full steps per level"))->capture_default_str();
  app.add_option("--" + p + "prior-weight", fit.prior_weight,
                 help("weight of the shape prior against the landmark terms (1: the paper's eq. 6)"))
      ->capture_default_str();
  app.add_option("--" + p + "shape-modes", fit.shape_modes,
                 help("shape modes the fit moves, the largest first (0: all; the others stay at the start's values)"))
      ->check(CLI::Range(0, 10000))
      ->capture_default_str();
  add_choice_option(app, "--" + p + "response", fit.approximation,
                    help("response map approximation: gaussian (the paper's eq. 5) or kde (mean-shift)"));
  if (names.experiments) add_experiment_options(app, fit, p, help);
}

void add_own_texture_options(CLI::App& app, TrackerOptions& tracker, const std::string& what) {
  const HelpText help(what);
  app.add_option("--own-texture-weight", tracker.own_texture_weight,
                 help("the frame-to-frame fits' eye and lip template this far (0-1) from the model's mean towards "
                      "the face's own texture (0: the model's mean)"))
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--own-texture-update", tracker.own_texture_update,
                 help("every --own-texture-interval tracked frames, the face's own texture moved this far (0-1) "
                      "towards the frame's (0: kept from the detection fit)"))
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--own-texture-interval", tracker.own_texture_update_interval,
                 help("tracked frames between the updates of the face's own texture"))
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
}

CLI::Option* add_config_option(CLI::App& app) {
  app.allow_config_extras(false);  // a misspelt option is an error, not silently ignored
  return app
      .set_config("--config", "",
                  "Read options from this file (TOML or INI: one 'name = value' line per option, named without "
                  "the dashes, e.g. prior-weight = 1.5; lists as [7, 5]); the command line wins")
      // CLI11 would open a pipe or a device and wait on it forever (issue 20's rule: only regular
      // files are read); the check runs before the file is opened.
      ->check(
          [](const std::string& path) {
            std::error_code ec;
            if (!std::filesystem::exists(path, ec)) return path + ": no such file";
            if (!std::filesystem::is_regular_file(path, ec))
              return path + (std::filesystem::is_directory(path, ec) ? ": is a folder" : ": is not a regular file");
            return std::string();
          },
          "FILE");
}

}  // namespace facetrack::apps
