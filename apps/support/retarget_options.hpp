#pragma once
// The animation options of ft-track --avatar and ft-retarget, bound once to
// SequenceRetargetOptions (the calibration of the neutral face and the per-frame solve).

#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>

#include "facetrack/retarget/sequence_retargeter.hpp"

namespace facetrack::apps {

// Adds the options to `app` (which may be an option group), under the help heading `group` (""
// for the app's own). `prefix` goes before each help line.
void add_retarget_options(CLI::App& app, SequenceRetargetOptions& options, const std::string& group,
                          const std::string& prefix = {});

// The animation's files besides the CSV, as ft-track --avatar and ft-retarget both write them:
// --gltf (the avatar with the animation), --gltf-head-node and --livelink-csv.
void add_animation_file_options(CLI::App& app, std::filesystem::path& gltf, std::string& gltf_head_node,
                                std::filesystem::path& livelink_csv);

}  // namespace facetrack::apps
