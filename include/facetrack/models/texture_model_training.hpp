#pragma once
// Training the texture model: the mean-shape frame, its triangulation and region mask, and PCA
// of the normalised masked textures of the training faces (and their mirrors).

#include <array>
#include <functional>
#include <vector>

#include "facetrack/core/dataset.hpp"
#include "facetrack/core/enum_words.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/models/shape_model.hpp"
#include "facetrack/models/texture_model.hpp"

namespace facetrack {

// Which part of the face the texture model covers.
enum class TextureRegion {
  EyesAndLips,  // the paper's: the hulls of either eye and of the outer lips
  Face,         // the hull of all 68 landmarks: the texture then also speaks for the brows, the
                // nose and, through the shape model, the jaw
};
const char* to_string(TextureRegion region);  // "eyes-lips" or "face"

template <>
struct EnumWords<TextureRegion> {
  static constexpr const char* kind = "texture region";
  static constexpr std::array<EnumWord<TextureRegion>, 2> words{
      {{TextureRegion::EyesAndLips, "eyes-lips"}, {TextureRegion::Face, "face"}}};
};

struct TextureModelTrainingOptions {
  // The frame: the mean shape scaled so that its outer eye corners are this many pixels apart.
  double frame_inter_ocular = 40.0;
  // Border around the mean shape's bounding box, in frame pixels.
  int frame_border = 2;
  // The paper's eyes and lips, or the whole face. The face fits still images a little better
  // (best at frame_inter_ocular 20) but costs more and follows the eyelids of a video less, so
  // the default stays the paper's (docs/results.md: the texture region table under "What the
  // texture could give").
  TextureRegion region = TextureRegion::EyesAndLips;
  // The regions are their landmarks' convex hulls grown by this fraction of the inter-ocular
  // distance.
  double region_margin = 0.08;
  // Keep the fewest modes whose eigenvalues add up to this fraction of the total variance.
  double variance_fraction = 0.95;
  int max_modes = 0;  // 0: no limit
  // Also learn from the left-right mirror of every training image.
  Mirroring mirroring;

  void validate() const;  // throws Error
};

// The frame, triangulation and region mask for a 68-point shape model, without any texture.
TextureModel make_texture_frame(const ShapeModel& shape_model, const TextureModelTrainingOptions& options = {});

// Trains on images (8-bit grey, loaded) with their landmarks. `progress` (optional) is called
// with (done, total) as images are sampled. Throws Error if no image is usable.
TextureModel train_texture_model(const std::vector<LabelledImage>& images, const ShapeModel& shape_model,
                                 const TextureModelTrainingOptions& options = {},
                                 const std::function<void(int, int)>& progress = {});

}  // namespace facetrack
