#pragma once
// The four-letter tag that names a section of a model file (model_file.hpp). Each model class
// owns its tag as a constant beside its section version, e.g. ShapeModel::kSectionTag; this
// header is small so that model headers can hold one without the whole container.

#include <array>
#include <string>

namespace facetrack {

using SectionTag = std::array<char, 4>;

constexpr SectionTag make_tag(const char (&text)[5]) {
  return {text[0], text[1], text[2], text[3]};
}

// The tag as text for messages, escaped (printable(), file_error.hpp) when a corrupt file holds
// bytes that are not letters.
std::string tag_string(const SectionTag& tag);

}  // namespace facetrack
