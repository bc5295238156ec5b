#pragma once
// The iBUG 68-point markup: reading and writing .pts files, the point groups, and mirroring.

#include <array>
#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <utility>

#include "facetrack/core/geometry.hpp"

namespace facetrack {

namespace ibug68 {
constexpr int kNumPoints = 68;
constexpr int kRightEyeOuter = 36;  // the eye on the image's left (the subject's right)
constexpr int kLeftEyeOuter = 45;

// The face regions of the markup, as half-open point ranges [first, last).
struct Region {
  const char* name;
  int first;
  int last;
};
constexpr std::array<Region, 7> kRegions{{{"jaw", 0, 17},
                                          {"brows", 17, 27},
                                          {"nose", 27, 36},
                                          {"eyes", 36, 48},
                                          {"outer_lips", 48, 60},
                                          {"inner_lips", 60, 68},
                                          {"all", 0, 68}}};

// mirror_index()[i] is the point that i becomes when the face is flipped left to right
// (jaw, brows, eyes, nose wings and lips swap sides; the nose ridge and lip centres stay).
const std::array<int, kNumPoints>& mirror_index();

// Distance between the outer eye corners (36 and 45): the usual error normaliser.
double inter_ocular_distance(const Shape2D& shape);
}  // namespace ibug68

// Reads an iBUG .pts file (with or without the "version / n_points / { }" header) and converts
// its 1-based coordinates to 0-based pixel centres. Any line end (LF, CR LF, CR) and a UTF-8
// byte order mark are accepted, and numbers are read in any locale. Throws Error naming the file
// and the line for anything malformed, when expected_points > 0 and the count differs, and for a
// 68-point markup (expected_points 68) whose outer eye corners coincide (no error measure could
// be normalised by it).
Shape2D read_pts(const std::filesystem::path& path, int expected_points = ibug68::kNumPoints);

// Writes a .pts file with the standard header, converting back to 1-based coordinates (10
// significant digits, in any locale).
// Written to a temporary name and renamed, so a failure never leaves a truncated file.
void write_pts(const std::filesystem::path& path, const Shape2D& shape);

// How labelled training faces are mirrored: every training stage adds the flipped copy of each
// photo, its points flipped and relabelled (ibug68::mirror_index), to double the data.
//
// A point at x lies at (W - 1) - x in the flipped photo only if the labels mark the pixel centres
// they name. Labels can sit a constant distance right of the content they mark (a tool's or a
// conversion's convention); the flip moves such labels left of theirs, so the mirrored copies
// disagree with the originals by twice the offset, and a model trained on both learns their
// average: on every photo labelled the same way it errs by the offset. 300-W's photos in
// ../shared are labelled about 1 px right of their content (measure_label_x_offset: 1.00 px on
// the fit split, 1.03 on all 2,012), which cost the fit-split model 0.10 points of dev NME
// (docs/results.md, "The labels' offset under mirroring").
struct Mirroring {
  bool enabled = true;
  // Pixels the labels lie right of the content they mark: a point at x flips to
  // (W - 1) - x + 2 * label_x_offset, where the flipped content's label belongs.
  double label_x_offset = 0.0;
};

// Flips a 68-point shape left to right about the vertical axis x' = (width - 1) - x of an image
// `image_width` pixels wide, plus twice the labels' x offset (Mirroring), and relabels the points
// with ibug68::mirror_index().
Shape2D mirror_shape(const Shape2D& shape, int image_width, double label_x_offset = 0.0);

// Flips an image and its 68-point shape together (mirror_shape).
std::pair<cv::Mat, Shape2D> mirror(const cv::Mat& image, const Shape2D& shape, double label_x_offset = 0.0);

// A flat surface in front of the lower face (a desk, a wall, a hand), for training on faces whose
// chin and mouth are hidden: everything on the chin's side of a line across the face is painted
// over. The line crosses the face `height` of the way from the chin (point 8) up to the nose's base
// (33), square to that direction turned by `tilt_degrees`; the surface is grey `level` plus
// `shading` grey levels per inter-ocular distance along the line, plus Gaussian noise of sd `noise`.
struct LowerFaceOccluder {
  double height = 0.3;
  double tilt_degrees = 0.0;
  double level = 128.0;
  double shading = 0.0;
  double noise = 0.0;
};

// `image` (8-bit grey) with `occluder` in front of the 68-point `shape`'s lower face; `noise_seed`
// seeds the surface's noise.
cv::Mat occlude_lower_face(const cv::Mat& image, const Shape2D& shape, const LowerFaceOccluder& occluder,
                           std::uint64_t noise_seed = 1);

}  // namespace facetrack
