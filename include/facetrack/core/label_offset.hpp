#pragma once
// Measuring how far right of their content a set of labelled photos is labelled: the
// Mirroring::label_x_offset that makes a photo's mirrored copy agree with the photo.
//
// The measure needs no model: a population of faces looks the same as its mirror image. So the
// mean of the patches around point i in the photos must match the mean of the patches around
// point i in the mirrored photos, once the mirrored points are moved by twice the offset. Each
// point's two mean patches are compared at shifts of the mirrored points along x, the squared
// differences (each point's scaled by its smallest) are summed over the points, and the best
// shift, refined by a parabola through its neighbours, is twice the offset. Only faces near the
// median size are used, so that the mean patches stay sharp.

#include <vector>

#include "facetrack/core/dataset.hpp"

namespace facetrack {

struct LabelOffsetOptions {
  // The patches around each point: (2 r + 1) pixels square, in the photo's own pixels.
  int patch_radius = 10;
  // The offsets searched: -max_offset to +max_offset pixels in steps of `step` (the mirrored
  // points move by twice each).
  double max_offset = 2.0;
  double step = 0.125;
  // Faces used at most, taken evenly through the list; fewer than min_faces usable ones (68
  // points, image loaded, inter-ocular distance within [1/size_ratio, size_ratio] of the median)
  // and no offset is measured.
  int max_faces = 600;
  int min_faces = 20;
  double size_ratio = 1.33;

  void validate() const;  // throws Error
};

struct LabelOffsetEstimate {
  double x_offset = 0.0;  // pixels the labels lie right of their content
  int faces = 0;          // faces it was measured on; 0: too few, nothing measured
  // Whether the best offset was inside the searched range (false: it is the range's end, and
  // the labels may lie further off).
  bool inside_range = false;
  bool measured() const { return faces > 0; }
};

// Measures the labels' x offset of `faces` (68-point iBUG shapes; images 8-bit grey). Throws
// Error for invalid options.
LabelOffsetEstimate measure_label_x_offset(const std::vector<LabelledImage>& faces,
                                           const LabelOffsetOptions& options = {});

}  // namespace facetrack
