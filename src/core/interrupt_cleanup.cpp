#include "facetrack/core/interrupt_cleanup.hpp"

#include <unistd.h>

#include <csignal>
#include <cstring>
#include <mutex>
#include <string>

namespace fs = std::filesystem;

namespace facetrack {

namespace {

// Fixed storage, so that the signal handler touches no allocator: each slot holds a path as a
// C string, or is empty.
constexpr int kTemporarySlots = 16;
constexpr std::size_t kTemporaryPathMax = 4096;
char temporary_paths[kTemporarySlots][kTemporaryPathMax];
volatile std::sig_atomic_t temporary_used[kTemporarySlots];
std::mutex temporary_mutex;

extern "C" void remove_temporaries_and_reraise(int signal_number) {
  for (int i = 0; i < kTemporarySlots; ++i)
    if (temporary_used[i]) ::unlink(temporary_paths[i]);  // async-signal-safe
  std::signal(signal_number, SIG_DFL);
  std::raise(signal_number);
}

// A signal that the process inherited as ignored stays ignored: under nohup a closed terminal's
// SIGHUP, and in a shell's background job Ctrl-C's SIGINT, must not stop the run.
void handle_unless_ignored(int signal_number) {
  struct sigaction current {};
  if (::sigaction(signal_number, nullptr, &current) == 0 && current.sa_handler == SIG_IGN) return;
  std::signal(signal_number, remove_temporaries_and_reraise);
}

}  // namespace

void register_temporary_file(const fs::path& path) {
  const std::string text = path.string();
  if (text.size() >= kTemporaryPathMax) return;
  const std::lock_guard<std::mutex> lock(temporary_mutex);
  for (int i = 0; i < kTemporarySlots; ++i) {
    if (temporary_used[i]) continue;
    std::memcpy(temporary_paths[i], text.c_str(), text.size() + 1);
    temporary_used[i] = 1;
    return;
  }
}

void unregister_temporary_file(const fs::path& path) {
  const std::string text = path.string();
  const std::lock_guard<std::mutex> lock(temporary_mutex);
  for (int i = 0; i < kTemporarySlots; ++i)
    if (temporary_used[i] && text == temporary_paths[i]) temporary_used[i] = 0;
}

void install_interrupt_cleanup() {
  for (const int signal_number : {SIGINT, SIGTERM, SIGHUP}) handle_unless_ignored(signal_number);
}

}  // namespace facetrack
