// ft-train-prior: trains the animation prior of ft-retarget (a Gaussian mixture over the
// current and previous blendshape coefficient vectors, by EM) from coefficient sequences:
// retargeted tracking CSVs (--csv) and/or synthetic sequences (--synthetic-seconds).

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "app_common.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/core/tracking_csv.hpp"
#include "facetrack/retarget/animation_prior_training.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/retargeter.hpp"

using namespace facetrack;

namespace {

// Beyond these the input is a mistake: a synthetic set of a year, a weight of a hundred.
constexpr double kMaxSyntheticSeconds = 1e6;
constexpr double kMaxCoefficient = 100.0;

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "ft-train-prior: train the animation prior (Gaussian mixture over (b, b_-1, ..., b_-h)) of ft-retarget by EM"};
  std::filesystem::path avatar_path = apps::shared_data_root() / "avatars" / "ict-face" / "ict-face.glb";
  std::filesystem::path landmark_file;
  std::vector<std::filesystem::path> csv_files;
  std::filesystem::path out;
  double synthetic_seconds = 0;
  std::vector<std::string> excluded = RetargetOptions{}.excluded_prefixes;  // the solve's default
  AnimationPriorTrainingOptions options;
  SyntheticAnimationOptions synthetic;
  int sequences = 10;

  app.add_option("--avatar", avatar_path, "Avatar (.glb/.gltf or OBJ folder) whose blendshape names the prior covers")
      ->capture_default_str();
  app.add_option("--avatar-landmarks", landmark_file, "Landmark vertex file (default: beside the avatar)");
  app.add_option("--csv", csv_files,
                 "Tracking CSVs with blendshape coefficient columns (e.g. written by ft-retarget); failed rows "
                 "split a file into separate sequences");
  app.add_option("--synthetic-seconds", synthetic_seconds,
                 "Add this many seconds of synthetic coefficient sequences (see docs/retargeting.md)")
      ->capture_default_str();
  app.add_option("--synthetic-sequences", sequences, "Split the synthetic seconds into this many sequences")
      ->capture_default_str();
  app.add_option("--fps", synthetic.fps, "Frame rate of the synthetic sequences")->capture_default_str();
  app.add_option("--exclude", excluded, "Blendshape name prefixes the prior leaves out (as ft-retarget's solve)")
      ->capture_default_str();
  app.add_option("--components", options.components, "Mixture components")->capture_default_str();
  app.add_option("--history", options.history, "Previous frames in each sample (h)")->capture_default_str();
  app.add_option("--regularization", options.regularization, "Variance added to every covariance diagonal")
      ->capture_default_str();
  app.add_option("--history-noise", options.history_noise,
                 "Noise (standard deviation) added to the history blocks of the samples, standing for the "
                 "retargeter's estimation error")
      ->capture_default_str();
  app.add_option("--max-iterations", options.max_iterations, "EM iterations at most")->capture_default_str();
  app.add_option("--max-samples", options.max_samples, "Samples used at most, evenly spaced (0: all)")
      ->capture_default_str();
  app.add_option("--seed", options.seed, "Seed of the synthetic sequences and of EM's k-means start")
      ->capture_default_str();
  app.add_option("--out", out, "Prior file to write (.ftm)")->required();
  return apps::run_tool("ft-train-prior", app, argc, argv, [&] {
    apps::validate_usage(options, synthetic);
    if (!(synthetic_seconds >= 0 && synthetic_seconds <= kMaxSyntheticSeconds) || sequences < 1)
      throw apps::UsageError("--synthetic-seconds must be in [0, " +
                             std::to_string(static_cast<int>(kMaxSyntheticSeconds)) + "], --synthetic-sequences >= 1");
    if (csv_files.empty() && synthetic_seconds <= 0)
      throw apps::UsageError("nothing to train on: give --csv and/or --synthetic-seconds");
    std::vector<apps::NamedFile> inputs = apps::avatar_inputs("--avatar", avatar_path);
    inputs.push_back({"--avatar-landmarks", landmark_file});
    for (const auto& file : csv_files) inputs.push_back({"--csv", file});
    apps::check_outputs(inputs, {{"--out", out}});
    apps::check_model_output(out, AnimationPrior::kSectionTag);
    const Avatar avatar = load_avatar(avatar_path, landmark_file);
    std::vector<std::string> names;
    std::vector<int> columns;
    for (int j = 0; j < avatar.num_blendshapes(); ++j) {
      const std::string& n = avatar.names()[static_cast<std::size_t>(j)];
      bool skip = false;
      for (const auto& p : excluded) skip = skip || (!p.empty() && n.rfind(p, 0) == 0);
      if (!skip) {
        names.push_back(n);
        columns.push_back(j);
      }
    }

    std::vector<Eigen::MatrixXd> data;
    long csv_frames = 0;
    for (const auto& file : csv_files) {
      const TrackingCsv csv = read_tracking_csv(file);
      std::vector<int> index;
      for (const auto& n : names) {
        const auto it = std::find(csv.coefficient_names.begin(), csv.coefficient_names.end(), n);
        if (it == csv.coefficient_names.end()) throw Error(file.string() + ": no coefficient column " + n);
        index.push_back(static_cast<int>(it - csv.coefficient_names.begin()));
      }
      std::vector<Eigen::VectorXd> run;
      auto flush = [&] {
        if (run.size() > static_cast<std::size_t>(options.history)) {
          Eigen::MatrixXd m(static_cast<Eigen::Index>(run.size()), static_cast<Eigen::Index>(names.size()));
          for (std::size_t t = 0; t < run.size(); ++t) m.row(static_cast<Eigen::Index>(t)) = run[t].transpose();
          data.push_back(std::move(m));
          csv_frames += static_cast<long>(run.size());
        }
        run.clear();
      };
      for (const auto& f : csv.frames) {
        Eigen::VectorXd b(static_cast<Eigen::Index>(names.size()));
        bool ok = f.success;
        for (std::size_t k = 0; k < index.size() && ok; ++k) {
          const double value = f.coefficients[static_cast<std::size_t>(index[k])];
          b(static_cast<Eigen::Index>(k)) = value;
          ok = std::isfinite(value);
          if (ok && std::abs(value) > kMaxCoefficient)
            throw Error(file.string() + ": frame " + std::to_string(f.frame) + ": coefficient " + names[k] + " = " +
                        std::to_string(value) + " is not a blendshape weight (expected about 0..1)");
        }
        if (ok)
          run.push_back(b);
        else
          flush();
      }
      flush();
      std::fprintf(stderr, "read %s\n", file.string().c_str());
    }
    const int synthetic_frames = static_cast<int>(synthetic_seconds * synthetic.fps / sequences);
    if (synthetic_seconds > 0) {
      for (int s = 0; s < sequences; ++s) {
        SyntheticAnimationOptions o = synthetic;
        o.seed = options.seed * 1000u + static_cast<unsigned>(s);
        data.push_back(synthesize_animation(names, synthetic_frames, o));
      }
    }

    std::ostringstream description;
    description << "GMM, " << options.components << " components, h = " << options.history << ", " << names.size()
                << " blendshapes; trained by EM (cv::ml::EM) on ";
    if (csv_frames > 0) description << csv_frames << " frames from " << csv_files.size() << " CSV file(s)";
    if (csv_frames > 0 && synthetic_seconds > 0) description << " and ";
    if (synthetic_seconds > 0)
      description << sequences << " x " << synthetic_frames << " frames of SYNTHETIC sequences (synthesize_animation, "
                  << synthetic.fps << " fps, seed " << options.seed << ")";
    description << "; command: ft-train-prior";
    for (int i = 1; i < argc; ++i) description << " " << argv[i];

    std::fprintf(stderr, "training on %zu sequences (EM, %d components) ...\n", data.size(), options.components);
    apps::Progress progress("EM", 1);
    const AnimationPrior prior = train_animation_prior(data, names, options, description.str());
    progress.finish();
    ModelFile file;
    prior.write(file);
    file.save(out);
    std::printf("prior written to %s\n%s\n", out.string().c_str(), prior.description().c_str());
    std::printf("component weights:");
    for (int k = 0; k < prior.num_components(); ++k) std::printf(" %.3f", prior.weights()(k));
    std::printf("\n");
    return 0;
  });
}
