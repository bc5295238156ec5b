#include "app_common.hpp"

#include <cctype>

#include <unistd.h>

#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>

#include "facetrack/core/error.hpp"
#include "facetrack/core/interrupt_cleanup.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/core/output_file.hpp"

namespace fs = std::filesystem;

namespace facetrack::apps {

bool is_gltf_file(const std::filesystem::path& avatar) {
  std::string extension = avatar.extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  std::error_code ec;
  return (extension == ".glb" || extension == ".gltf") && !std::filesystem::is_directory(avatar, ec);
}

int run_tool(const char* tool, CLI::App& app, int argc, char** argv, const std::function<int()>& body) {
  // FFmpeg prints its own lines for a broken video ("moov atom not found") before our one-line
  // error; OpenCV's FFmpeg backend reads its log level from here (-8: quiet). A value the user
  // set is kept.
  setenv("OPENCV_FFMPEG_LOGLEVEL", "-8", 0);
  install_interrupt_cleanup();  // Ctrl-C leaves no temporary files behind
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ConfigError& e) {
    // CLI11 says "INI was not able to parse NAME" for a name that is no option.
    std::cerr << tool << ": error: --config: " << e.what() << " (an unknown option or a bad value; see --help)"
              << std::endl;
    return 2;
  } catch (const CLI::ParseError& e) {
    std::cerr << tool << ": error: " << e.what() << " (see --help)" << std::endl;
    return 2;
  }
  try {
    return body();
  } catch (const UsageError& e) {
    std::cerr << tool << ": error: " << e.what() << " (see --help)" << std::endl;
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << tool << ": error: out of memory (are the sizes or counts given too large?)" << std::endl;
    return 1;
  } catch (const std::exception& e) {
    std::cerr << tool << ": error: " << e.what() << std::endl;
    return 1;
  }
}

namespace {

// One spelling per file: links and "." / ".." resolved as far as the path exists.
std::string same_file_key(const fs::path& path) {
  std::error_code ec;
  const fs::path canonical = fs::weakly_canonical(fs::absolute(path, ec), ec);
  return (ec ? fs::absolute(path) : canonical).lexically_normal().string();
}

}  // namespace

std::vector<NamedFile> avatar_inputs(const std::string& option, const fs::path& avatar) {
  if (avatar.empty()) return {};
  std::vector<NamedFile> inputs{{option, avatar}};
  std::error_code ec;
  if (fs::is_directory(avatar, ec))
    for (const auto& entry : fs::directory_iterator(avatar, ec))
      if (entry.is_regular_file(ec)) inputs.push_back({option, entry.path()});
  for (const char* name : {"landmarks_ibug68.txt", "ibug68_mean_neutral.txt", "ibug68_identity_basis.txt"})
    inputs.push_back({option, beside_avatar(avatar, name)});
  return inputs;
}

void check_outputs(const std::vector<NamedFile>& inputs, const std::vector<NamedFile>& outputs) {
  struct Seen {
    const NamedFile* file;  // the first file with this key
    bool input;
  };
  std::map<std::string, Seen> seen;
  for (const NamedFile& input : inputs)
    if (!input.path.empty()) seen.emplace(same_file_key(input.path), Seen{&input, true});
  for (const NamedFile& output : outputs) {
    if (output.path.empty()) continue;
    const auto [at, fresh] = seen.emplace(same_file_key(output_file(output.path)), Seen{&output, false});
    if (fresh) continue;
    const NamedFile& other = *at->second.file;
    throw Error(output.path.string() + ": " + output.option + " would write over " +
                (at->second.input ? "an input (" : "another output (") + other.option + " " + other.path.string() +
                ")");
  }
}

void check_model_output(const fs::path& path, const SectionTag& kind) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return;
  if (fs::is_directory(path, ec)) throw Error(path.string() + ": output is a folder");
  std::ifstream in(path, std::ios::binary);
  char magic[8] = {};
  in.read(magic, sizeof magic);
  if (!std::equal(std::begin(magic), std::end(magic), ModelFile::kMagic.begin()))
    throw Error(path.string() + ": exists and is not a facetrack model; refusing to overwrite it");
  bool same_kind = false;
  try {
    same_kind = ModelFile::load(path).has(kind);
  } catch (const Error&) {
    same_kind = true;  // a damaged model of ours may be replaced
  }
  if (!same_kind)
    throw Error(path.string() + ": exists and is another kind of facetrack model (no " + tag_string(kind) +
                " section); refusing to overwrite it");
}

Progress::Progress(std::string stage, int total)
    : stage_(std::move(stage)), total_(total), tty_(isatty(STDERR_FILENO) != 0) {
  start_ = last_ = std::chrono::steady_clock::now();
}

void Progress::update(int done, const std::string& detail) {
  const auto now = std::chrono::steady_clock::now();
  // Without a known total (a camera) a log gets a line every 10 s.
  const int decile =
      total_ > 0 ? done * 10 / total_ : static_cast<int>(std::chrono::duration<double>(now - start_).count() / 10.0);
  if (tty_ ? now - last_ < std::chrono::milliseconds(200) && (total_ <= 0 || done < total_) : decile == last_decile_)
    return;
  std::string count = std::to_string(done);
  if (total_ > 0) count += "/" + std::to_string(total_);
  if (!detail.empty()) count += " (" + detail + ")";
  std::fprintf(stderr, tty_ ? "\r%s: %s   " : "%s: %s\n", stage_.c_str(), count.c_str());
  last_decile_ = decile;
  last_ = now;
}

void Progress::finish() {
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::fprintf(stderr, "%s%s: done in %.1f s\n", tty_ ? "\r" : "", stage_.c_str(), seconds);
}

void StagedProgress::operator()(const std::string& stage, int done, int total) {
  if (!current_ || stage != stage_) {
    if (current_) current_->finish();
    current_ = std::make_unique<Progress>(stage, total);
    stage_ = stage;
  }
  current_->update(done);
}

void StagedProgress::finish() {
  if (current_) current_->finish();
  current_.reset();
}

ProfileRefitOptions profile_refit_options(const FaceModel& model, bool enabled, double min_yaw_degrees,
                                          const std::filesystem::path& landmarks_3d) {
  ProfileRefitOptions options;
  options.enabled = enabled;
  options.min_yaw_degrees = min_yaw_degrees;
  options.validate();
  if (enabled && !model.profiles.empty()) options.head_pose = head_pose_estimator(model, landmarks_3d);
  return options;
}

}  // namespace facetrack::apps
