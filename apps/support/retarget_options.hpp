#pragma once
// The animation options of ft-track --avatar and ft-retarget, bound once to
// SequenceRetargetOptions (the calibration of the neutral face and the per-frame solve).

#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>

#include "facetrack/retarget/sequence_retargeter.hpp"

namespace facetrack::apps {

// The names of the animation prior's weight: ft-retarget has no other prior and takes the short
// one too; ft-track's --prior-weight is the still-image fit's shape prior (option groups do not
// see each other's names, so a second --prior-weight there would never be reached).
inline constexpr const char* kAnimationPriorWeightNames = "--prior-weight,--animation-prior-weight";
inline constexpr const char* kAnimationPriorWeightLongName = "--animation-prior-weight";

// Adds the options to `app` (which may be an option group), under the help heading `group` (""
// for the app's own). `prefix` goes before each help line.
void add_retarget_options(CLI::App& app, SequenceRetargetOptions& options, const std::string& group,
                          const std::string& prefix = {},
                          const std::string& prior_weight_names = kAnimationPriorWeightNames);

// The animation's files besides the CSV, as ft-track --avatar and ft-retarget both write them:
// --gltf (the avatar with the animation), --gltf-head-node and --livelink-csv.
void add_animation_file_options(CLI::App& app, std::filesystem::path& gltf, std::string& gltf_head_node,
                                std::filesystem::path& livelink_csv);

}  // namespace facetrack::apps
