#pragma once
// The words of an enum, written once: how the command line, the files and the messages spell
// each value. An enum with words specialises EnumWords beside its to_string (which returns
// enum_word), and gets from here the reverse mapping (parse_enum, find_enum) and the list of its
// words, so that no tool maps words to values by hand.
//
//   template <>
//   struct EnumWords<FitMethod> {
//     static constexpr const char* kind = "fit method";
//     static constexpr std::array<EnumWord<FitMethod>, 2> words{{{FitMethod::Clm, "clm"}, ...}};
//   };

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "facetrack/core/error.hpp"

namespace facetrack {

template <typename Enum>
struct EnumWord {
  Enum value;
  const char* word;
};

// Specialised for every enum with words: `kind` names the enum in messages, `words` lists every
// value once, in the order help texts show them.
template <typename Enum>
struct EnumWords;

// The word of `value` ("unknown" for a value outside the list, e.g. a cast integer).
template <typename Enum>
const char* enum_word(Enum value) {
  for (const auto& entry : EnumWords<Enum>::words)
    if (entry.value == value) return entry.word;
  return "unknown";
}

// The value spelled `word` (exactly, case included), or nothing.
template <typename Enum>
std::optional<Enum> find_enum(std::string_view word) {
  for (const auto& entry : EnumWords<Enum>::words)
    if (word == entry.word) return entry.value;
  return std::nullopt;
}

// Every word of the enum, in its list's order.
template <typename Enum>
std::vector<std::string> enum_words() {
  std::vector<std::string> words;
  for (const auto& entry : EnumWords<Enum>::words) words.emplace_back(entry.word);
  return words;
}

// The words joined by `separator`, e.g. "clm, clm+aam".
template <typename Enum>
std::string enum_word_list(std::string_view separator = ", ") {
  std::string list;
  for (const auto& entry : EnumWords<Enum>::words) {
    if (!list.empty()) list += separator;
    list += entry.word;
  }
  return list;
}

// The value spelled `word`; throws Error ("'kde2' is not a response approximation (one of:
// gaussian, kde)") for any other word.
template <typename Enum>
Enum parse_enum(std::string_view word) {
  if (const std::optional<Enum> value = find_enum<Enum>(word)) return *value;
  throw Error("'" + std::string(word) + "' is not a " + EnumWords<Enum>::kind + " (one of: " + enum_word_list<Enum>() +
              ")");
}

}  // namespace facetrack
