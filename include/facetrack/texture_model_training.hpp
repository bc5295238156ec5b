#pragma once
// Training the texture model: the mean-shape frame, its triangulation and region mask, and PCA
// of the normalised masked textures of the training faces (and their mirrors).

#include <functional>
#include <vector>

#include "facetrack/dataset.hpp"
#include "facetrack/shape_model.hpp"
#include "facetrack/texture_model.hpp"

namespace facetrack {

struct TextureModelTrainingOptions {
  // The frame: the mean shape scaled so that its outer eye corners are this many pixels apart.
  double frame_inter_ocular = 40.0;
  // Border around the mean shape's bounding box, in frame pixels.
  int frame_border = 2;
  // The eye and lip regions are their landmarks' convex hulls grown by this fraction of the
  // inter-ocular distance.
  double region_margin = 0.08;
  // Keep the fewest modes whose eigenvalues add up to this fraction of the total variance.
  double variance_fraction = 0.95;
  int max_modes = 0;  // 0: no limit
  // Also learn from the left-right mirror of every training image.
  bool add_mirrored = true;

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
