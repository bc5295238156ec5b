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

// The command line, beyond the library's option structs.
struct ToolOptions {
  std::filesystem::path avatar, landmark_file, out;
  std::vector<std::filesystem::path> csv_files;
  double synthetic_seconds = 0;
  int sequences = 10;
  std::vector<std::string> excluded = RetargetOptions{}.excluded_prefixes;  // the solve's default
  AnimationPriorTrainingOptions training;
  SyntheticAnimationOptions synthetic;
};

void add_options(CLI::App& app, ToolOptions& o) {
  app.add_option("--avatar", o.avatar, "Avatar (.glb/.gltf or OBJ folder) whose blendshape names the prior covers")
      ->capture_default_str();
  app.add_option("--avatar-landmarks", o.landmark_file, "Landmark vertex file (default: beside the avatar)");
  app.add_option("--csv", o.csv_files,
                 "Tracking CSVs with blendshape coefficient columns (e.g. written by ft-retarget); failed rows "
                 "split a file into separate sequences");
  app.add_option("--synthetic-seconds", o.synthetic_seconds,
                 "Add this many seconds of synthetic coefficient sequences (see docs/retargeting.md)")
      ->capture_default_str();
  app.add_option("--synthetic-sequences", o.sequences, "Split the synthetic seconds into this many sequences")
      ->capture_default_str();
  app.add_option("--fps", o.synthetic.fps, "Frame rate of the synthetic sequences")->capture_default_str();
  app.add_option("--exclude", o.excluded, "Blendshape name prefixes the prior leaves out (as ft-retarget's solve)")
      ->capture_default_str();
  AnimationPriorTrainingOptions& t = o.training;
  app.add_option("--components", t.components, "Mixture components")->capture_default_str();
  app.add_option("--history", t.history, "Previous frames in each sample (h)")->capture_default_str();
  app.add_option("--regularization", t.regularization, "Variance added to every covariance diagonal")
      ->capture_default_str();
  app.add_option("--history-noise", t.history_noise,
                 "Noise (standard deviation) added to the history blocks of the samples, standing for the "
                 "retargeter's estimation error")
      ->capture_default_str();
  app.add_option("--max-iterations", t.max_iterations, "EM iterations at most")->capture_default_str();
  app.add_option("--max-samples", t.max_samples, "Samples used at most, evenly spaced (0: all)")->capture_default_str();
  app.add_option("--seed", t.seed, "Seed of the synthetic sequences and of EM's k-means start")->capture_default_str();
  app.add_option("--out", o.out, "Prior file to write (.ftm)")->required();
}

void check_usage_and_files(const ToolOptions& o) {
  apps::validate_usage(o.training, o.synthetic);
  if (!(o.synthetic_seconds >= 0 && o.synthetic_seconds <= kMaxSyntheticSeconds) || o.sequences < 1)
    throw apps::UsageError("--synthetic-seconds must be in [0, " +
                           std::to_string(static_cast<int>(kMaxSyntheticSeconds)) + "], --synthetic-sequences >= 1");
  if (o.csv_files.empty() && o.synthetic_seconds <= 0)
    throw apps::UsageError("nothing to train on: give --csv and/or --synthetic-seconds");
  std::vector<apps::NamedFile> inputs = apps::avatar_inputs("--avatar", o.avatar);
  inputs.push_back({"--avatar-landmarks", o.landmark_file});
  for (const auto& file : o.csv_files) inputs.push_back({"--csv", file});
  apps::check_outputs(inputs, {{"--out", o.out}});
  apps::check_model_output(o.out, AnimationPrior::kSectionTag);
}

// The avatar's blendshapes that the prior covers: those whose names start with no excluded prefix.
std::vector<std::string> covered_names(const Avatar& avatar, const std::vector<std::string>& excluded) {
  std::vector<std::string> names;
  for (const std::string& n : avatar.names()) {
    bool skip = false;
    for (const auto& p : excluded) skip = skip || (!p.empty() && n.rfind(p, 0) == 0);
    if (!skip) names.push_back(n);
  }
  return names;
}

// The sequences of one CSV: its runs of frames whose coefficients are all finite (a failed row
// ends a run), those longer than the history; `frames` counts their rows.
std::vector<Eigen::MatrixXd> csv_sequences(const std::filesystem::path& file, const std::vector<std::string>& names,
                                           int history, long& frames) {
  const TrackingCsv csv = read_tracking_csv(file);
  std::vector<int> index;
  for (const auto& n : names) {
    const auto it = std::find(csv.coefficient_names.begin(), csv.coefficient_names.end(), n);
    if (it == csv.coefficient_names.end()) throw Error(file.string() + ": no coefficient column " + n);
    index.push_back(static_cast<int>(it - csv.coefficient_names.begin()));
  }
  std::vector<Eigen::MatrixXd> sequences;
  std::vector<Eigen::VectorXd> run;
  const auto flush = [&] {
    if (run.size() > static_cast<std::size_t>(history)) {
      Eigen::MatrixXd m(static_cast<Eigen::Index>(run.size()), static_cast<Eigen::Index>(names.size()));
      for (std::size_t t = 0; t < run.size(); ++t) m.row(static_cast<Eigen::Index>(t)) = run[t].transpose();
      sequences.push_back(std::move(m));
      frames += static_cast<long>(run.size());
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
  return sequences;
}

// The prior's description: what it was trained on, and the command that trained it.
std::string describe(const ToolOptions& o, std::size_t names, long csv_frames, int synthetic_frames, int argc,
                     char** argv) {
  std::ostringstream description;
  description << "GMM, " << o.training.components << " components, h = " << o.training.history << ", " << names
              << " blendshapes; trained by EM (cv::ml::EM) on ";
  if (csv_frames > 0) description << csv_frames << " frames from " << o.csv_files.size() << " CSV file(s)";
  if (csv_frames > 0 && o.synthetic_seconds > 0) description << " and ";
  if (o.synthetic_seconds > 0)
    description << o.sequences << " x " << synthetic_frames << " frames of SYNTHETIC sequences (synthesize_animation, "
                << o.synthetic.fps << " fps, seed " << o.training.seed << ")";
  description << "; command: ft-train-prior";
  for (int i = 1; i < argc; ++i) description << " " << argv[i];
  return description.str();
}

int train_prior(const ToolOptions& o, int argc, char** argv) {
  check_usage_and_files(o);
  const Avatar avatar = load_avatar(o.avatar, o.landmark_file);
  const std::vector<std::string> names = covered_names(avatar, o.excluded);
  std::vector<Eigen::MatrixXd> data;
  long csv_frames = 0;
  for (const auto& file : o.csv_files)
    for (auto& sequence : csv_sequences(file, names, o.training.history, csv_frames))
      data.push_back(std::move(sequence));
  const int synthetic_frames = static_cast<int>(o.synthetic_seconds * o.synthetic.fps / o.sequences);
  if (o.synthetic_seconds > 0) {
    for (int s = 0; s < o.sequences; ++s) {
      SyntheticAnimationOptions synthetic = o.synthetic;
      synthetic.seed = o.training.seed * 1000u + static_cast<unsigned>(s);
      data.push_back(synthesize_animation(names, synthetic_frames, synthetic));
    }
  }
  std::fprintf(stderr, "training on %zu sequences (EM, %d components) ...\n", data.size(), o.training.components);
  apps::Progress progress("EM", 1);
  const AnimationPrior prior = train_animation_prior(
      data, names, o.training, describe(o, names.size(), csv_frames, synthetic_frames, argc, argv));
  progress.finish();
  ModelFile file;
  prior.write(file);
  file.save(o.out);
  std::printf("prior written to %s\n%s\n", o.out.string().c_str(), prior.description().c_str());
  std::printf("component weights:");
  for (int k = 0; k < prior.num_components(); ++k) std::printf(" %.3f", prior.weights()(k));
  std::printf("\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "ft-train-prior: train the animation prior (Gaussian mixture over (b, b_-1, ..., b_-h)) of ft-retarget by EM"};
  ToolOptions options;
  options.avatar = apps::shared_data_root() / "avatars" / "ict-face" / "ict-face.glb";
  add_options(app, options);
  return apps::run_tool("ft-train-prior", app, argc, argv, [&] { return train_prior(options, argc, argv); });
}
