#pragma once
// What every ft-* tool shares: the top-level error handling that turns a facetrack::Error into
// one line and exit code 1, the checks of outputs against inputs, and progress lines on stderr.
// The option binding, which the benchmarks share too, is cli_options.hpp (ft_tool_support).

#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "cli_options.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/retarget/avatar.hpp"  // beside_avatar, which the tools use with their avatar options
#include "facetrack/core/section_tag.hpp"
#include "facetrack/track/image_aligner.hpp"

namespace facetrack::apps {

// An avatar given as a glTF file (.glb or .gltf, any case), not an OBJ folder.
bool is_gltf_file(const std::filesystem::path& avatar);

// A usage mistake that only shows after parsing (options that contradict each other, nothing to
// do, a value out of range that CLI11 does not check): run_tool reports it like a parse error.
struct UsageError : Error {
  using Error::Error;
};

// Options structs' validate() throws Error; for values given on the command line that is a usage
// mistake, so it is rethrown as a UsageError.
template <typename... Options>
void validate_usage(const Options&... options) {
  try {
    (options.validate(), ...);
  } catch (const UsageError&) {
    throw;
  } catch (const Error& e) {
    throw UsageError(e.what());
  }
}

// Parses the command line into `app`'s bound options, then runs `body`. --help prints the help
// and returns 0. A usage error (unknown option, bad value, missing required option, or a
// UsageError thrown by `body`) prints one line, "<tool>: error: <message> (see --help)", and
// returns 2. Another exception from `body` prints "<tool>: error: <message>" and returns 1;
// otherwise what `body` returns.
int run_tool(const char* tool, CLI::App& app, int argc, char** argv, const std::function<int()>& body);

// A file that a run reads or writes, with the option that named it (for the messages).
struct NamedFile {
  std::string option;
  std::filesystem::path path;
};

// Everything an avatar option reads: the avatar file (or every file of an OBJ folder) and the
// landmark files that come with it (beside_avatar), for check_outputs. Empty for no avatar.
std::vector<NamedFile> avatar_inputs(const std::string& option, const std::filesystem::path& avatar);

// Before any work: refuses (with Error, naming both options) an output that is the same file,
// by whatever name, as an input or as another output, and an output that
// facetrack::output_file() refuses (no such folder, a folder, a device, a pipe). Entries with
// an empty path are skipped.
void check_outputs(const std::vector<NamedFile>& inputs, const std::vector<NamedFile>& outputs);

// Refuses (with Error) to write over an existing file that is not a facetrack model, or that
// is a model without the section `kind` (a face model, ShapeModel::kSectionTag, where an
// animation prior, AnimationPrior::kSectionTag, would go, or the reverse).
void check_model_output(const std::filesystem::path& path, const SectionTag& kind);

// The still-image profile second pass as ft-track and ft-eval run it: on when `enabled`, the
// model has profile views and the 3D landmarks file exists (without it the frontal fit stands).
ProfileRefitOptions profile_refit_options(const FaceModel& model, bool enabled, double min_yaw_degrees,
                                          const std::filesystem::path& landmarks_3d);

// A progress line on stderr, redrawn in place at most every 0.2 s when stderr is a terminal
// and printed every 10% otherwise (so logs stay short).
class Progress {
 public:
  Progress(std::string stage, int total);
  // `detail` (optional) follows the count in brackets, e.g. "412 fps, 3 lost".
  void update(int done, const std::string& detail = {});
  void finish();

 private:
  std::string stage_;
  int total_;
  int last_decile_ = -1;
  bool tty_;
  std::chrono::steady_clock::time_point start_, last_;
};

// A `progress(stage, done, total)` callback for the training functions: one Progress line per
// stage, each finished when the next begins (and the last by finish()).
class StagedProgress {
 public:
  void operator()(const std::string& stage, int done, int total);
  void finish();

 private:
  std::unique_ptr<Progress> current_;
  std::string stage_;
};

}  // namespace facetrack::apps
