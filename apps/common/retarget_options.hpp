#pragma once
// The animation options of ft-track --avatar and ft-retarget, bound once to
// SequenceRetargetOptions (the calibration of the neutral face and the per-frame solve).

#include <CLI/CLI.hpp>

#include "facetrack/retarget/sequence_retargeter.hpp"

namespace facetrack::apps {

// Adds the options to `app` (which may be an option group), under the help heading `group` (""
// for the app's own). `prefix` goes before each help line.
void add_retarget_options(CLI::App& app, SequenceRetargetOptions& options, const std::string& group,
                          const std::string& prefix = {});

}  // namespace facetrack::apps
