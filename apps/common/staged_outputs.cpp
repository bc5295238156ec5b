#include "staged_outputs.hpp"

#include <signal.h>
#include <unistd.h>

#include <random>
#include <string>

#include "facetrack/core/error.hpp"
#include "facetrack/core/interrupt_cleanup.hpp"
#include "facetrack/core/output_file.hpp"

namespace fs = std::filesystem;

namespace facetrack::apps {

namespace {

// Holds off the signals that end a run (their handlers remove the registered temporary
// files) for the life of the object; a signal that arrives meanwhile is delivered afterwards.
class HeldSignals {
 public:
  HeldSignals() {
    sigset_t held;
    sigemptyset(&held);
    for (int signal_number : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&held, signal_number);
    sigprocmask(SIG_BLOCK, &held, &previous_);
  }
  ~HeldSignals() { sigprocmask(SIG_SETMASK, &previous_, nullptr); }
  HeldSignals(const HeldSignals&) = delete;
  HeldSignals& operator=(const HeldSignals&) = delete;

 private:
  sigset_t previous_;
};

fs::path hidden_beside(const fs::path& target, const std::string& kind) {
  std::random_device entropy;
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  return folder /
         ("." + target.stem().string() + "." + kind + "-" + std::to_string(entropy()) + target.extension().string());
}

}  // namespace

fs::path StagedOutputs::stage(const fs::path& output) {
  Entry entry{output, output_file(output), {}};
  entry.staged = hidden_beside(entry.target, "staged");
  register_temporary_file(entry.staged);
  entries_.push_back(entry);
  return entry.staged;
}

StagedOutputs::~StagedOutputs() {
  for (const Entry& entry : entries_) {
    unregister_temporary_file(entry.staged);
    std::error_code ec;
    if (!committed_) fs::remove(entry.staged, ec);
  }
}

void StagedOutputs::commit() {
  std::error_code ec;
  for (const Entry& entry : entries_)
    if (!fs::is_regular_file(entry.staged, ec))
      throw Error(entry.output.string() + ": was not written (nothing is replaced)");
  const HeldSignals held;
  // The old outputs stay reachable under a second name until every rename has worked.
  std::vector<fs::path> backups(entries_.size());
  std::vector<bool> existed(entries_.size(), false);
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    existed[i] = fs::exists(entries_[i].target, ec);
    if (!existed[i]) continue;
    backups[i] = hidden_beside(entries_[i].target, "previous");
    fs::create_hard_link(entries_[i].target, backups[i], ec);
    if (ec) backups[i].clear();  // a file system without hard links: no way back for this one
  }
  std::size_t done = 0;
  for (; done < entries_.size(); ++done) {
    fs::rename(entries_[done].staged, entries_[done].target, ec);
    if (ec) break;
  }
  const std::error_code failure = ec;
  if (done < entries_.size()) {
    for (std::size_t i = 0; i < done; ++i) {
      if (!backups[i].empty())
        fs::rename(backups[i], entries_[i].target, ec);
      else if (!existed[i])
        fs::remove(entries_[i].target, ec);
    }
  }
  for (const fs::path& backup : backups)
    if (!backup.empty()) fs::remove(backup, ec);
  if (done < entries_.size())
    throw Error(entries_[done].output.string() + ": cannot replace the file: " + failure.message() +
                " (no output was replaced)");
  committed_ = true;
}

}  // namespace facetrack::apps
