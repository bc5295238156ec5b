#pragma once
// Temporary files that an interrupted run must not leave behind.
//
// The writers (write_file_atomically, TemporaryOutput, the tools' video writers) register their
// temporary file while it is open. install_interrupt_cleanup(), called once by each tool,
// installs a handler for SIGINT (Ctrl-C), SIGTERM (kill, timeout) and SIGHUP (the terminal was
// closed) that removes the registered files and then lets the signal end the process as it
// would have. At most 16 files at once; beyond that a file is simply not registered.

#include <filesystem>

namespace facetrack {

void register_temporary_file(const std::filesystem::path& path);
void unregister_temporary_file(const std::filesystem::path& path);
void install_interrupt_cleanup();

}  // namespace facetrack
