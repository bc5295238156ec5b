#pragma once
// A run's outputs committed together: each output is written in full to a hidden staging name
// beside it, and only when every output of the run is complete does commit() rename them all
// onto their names. A run that fails, or is stopped by a signal that install_interrupt_cleanup()
// handles (interrupt_cleanup.hpp), before the commit leaves every old output as it was, and no staging
// file (they are registered for that cleanup). A SIGKILL can leave hidden staging files, never a
// replaced output.

#include <filesystem>
#include <vector>

namespace facetrack::apps {

class StagedOutputs {
 public:
  StagedOutputs() = default;
  ~StagedOutputs();  // removes the staging files of an uncommitted run
  StagedOutputs(const StagedOutputs&) = delete;
  StagedOutputs& operator=(const StagedOutputs&) = delete;

  // The name to write `output` to instead (".NAME.staged-N.EXT" in the same folder, so that the
  // rename stays on one file system and the extension still tells the format). Throws Error
  // when facetrack::output_file() refuses `output`.
  std::filesystem::path stage(const std::filesystem::path& output);

  // Renames every staged file onto its output, with SIGINT, SIGTERM and SIGHUP held off until
  // the last rename is done. A staged file that does not exist (its writer failed) is an Error
  // before anything is renamed. If a rename fails, the outputs already replaced get their old
  // files back (kept as hard links during the commit) and Error names the output.
  void commit();

 private:
  struct Entry {
    std::filesystem::path output;  // as given (for messages)
    std::filesystem::path target;  // output_file(output): what the rename replaces
    std::filesystem::path staged;
  };
  std::vector<Entry> entries_;
  bool committed_ = false;
};

}  // namespace facetrack::apps
