#pragma once
// Option binding shared by the tools (apps/) and the benchmarks: CLI11 options bound once to
// the library's option structs, with the enums' words from their EnumWords lists, and the
// shared data folder. Nothing here runs a tool (apps/common does that for the tools).

#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>
#include <vector>

#include "facetrack/core/enum_words.hpp"
#include "facetrack/fit/fitter.hpp"
#include "facetrack/track/tracker.hpp"

namespace facetrack::apps {

// $FACETRACK_DATA, else "../shared" (relative to the working directory).
std::filesystem::path shared_data_root();

namespace detail {

// CLI11's check for one word of Enum: the message lists the words ("--NAME: foo is not one of:
// a,b").
template <typename Enum>
std::string refuse_unknown_word(const std::string& given) {
  return find_enum<Enum>(given) ? std::string() : given + " is not one of: " + enum_word_list<Enum>(",");
}

}  // namespace detail

// `--NAME WORD` bound to an enum through its EnumWords: the help's type lists the words, the
// default shown is the word of `value`'s current setting, and a word not in the list is refused
// with the list. Works in config files (--config) too.
template <typename Enum>
CLI::Option* add_choice_option(CLI::App& app, const std::string& name, Enum& value, const std::string& help) {
  return app
      .add_option_function<std::string>(
          name, [&value](const std::string& given) { value = parse_enum<Enum>(given); }, help)
      ->check(&detail::refuse_unknown_word<Enum>, "")
      ->type_name("TEXT:{" + enum_word_list<Enum>(",") + "}")
      ->default_str(enum_word(value));
}

// `--NAME WORD...` bound to a list of an enum's values (one or more words).
template <typename Enum>
CLI::Option* add_choice_list_option(CLI::App& app, const std::string& name, std::vector<Enum>& values,
                                    const std::string& help) {
  std::string current;
  for (Enum value : values) current += (current.empty() ? "" : " ") + std::string(enum_word(value));
  return app
      .add_option_function<std::vector<std::string>>(
          name,
          [&values](const std::vector<std::string>& given) {
            values.clear();
            for (const std::string& word : given) values.push_back(parse_enum<Enum>(word));
          },
          help)
      ->check(&detail::refuse_unknown_word<Enum>, "")
      ->type_name("TEXT:{" + enum_word_list<Enum>(",") + "}")
      ->expected(1, -1)
      ->default_str(current);
}

// How add_fit_options names and explains one fit's options.
struct FitOptionNames {
  // Before every option's name, for a tool with several fits: "tracking-" gives
  // --tracking-windows.
  std::string prefix;
  // Before every help line: which fit this is ("Videos, fit from the previous frame").
  std::string what;
  // --method (a tool that compares methods binds a list of them itself).
  bool method = true;
  // Also the knobs for experiments (bench_fit): the covariance floor, the KDE kernel, the
  // temperatures, the final level's approximation and the texture term's internals.
  bool experiments = false;
};

// Binds the FitOptions fields to --<prefix>NAME options in `app` (or an option group), each
// showing its default: --method, --texture-weight, --texture-descent, --adaptive-weight,
// --windows, --rigid-iterations, --iterations, --prior-weight, --response, and with
// `names.experiments` also --final-response, --covariance-floor, --kde-sigma, --temperatures,
// --texture-scaling, --texture-scale-factor, --texture-weight-updates, --texture-levels,
// --texture-modes and --texture-blur. Values are checked by FitOptions::validate() afterwards.
void add_fit_options(CLI::App& app, FitOptions& fit, const FitOptionNames& names = {});

// Binds the tracker's own-texture template (TrackerOptions::own_texture_weight,
// own_texture_update, own_texture_update_interval) to --own-texture-weight,
// --own-texture-update and --own-texture-interval, each help line after `what` ("Videos").
void add_own_texture_options(CLI::App& app, TrackerOptions& tracker, const std::string& what = "");

// --config FILE: the options read from a file (TOML or INI, one "name = value" line per option,
// named without the dashes), given options on the command line taking precedence.
CLI::Option* add_config_option(CLI::App& app);

}  // namespace facetrack::apps
