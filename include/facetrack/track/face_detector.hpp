#pragma once
// Face detection for initialisation: OpenCV's Viola-Jones cascades from Debian's opencv-data,
// frontal first and, where it finds nothing, the profile cascade on the image and its mirror;
// where those find nothing (or, for fit_detected_face, where no fit from their boxes is sure of a
// face), the fallbacks: the frontal cascade on the image turned both ways (for tilted heads),
// dlib's HOG frontal face detector, and both on the image with its edges repeated (for a face
// that fills the picture). fit_detected_face chooses the box a fit starts from.

#include <algorithm>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace facetrack {

struct FaceDetectorOptions {
  std::filesystem::path frontal_cascade = "/usr/share/opencv4/haarcascades/haarcascade_frontalface_alt2.xml";
  // Empty disables the profile pass.
  std::filesystem::path profile_cascade = "/usr/share/opencv4/haarcascades/haarcascade_profileface.xml";
  double scale_factor = 1.1;
  int min_neighbours = 3;
  // The smallest face searched for, as a fraction of the image's shorter side (and at least
  // 24 px); smaller means slower.
  double min_face_fraction = 0.1;
  // Images are shrunk so that their longer side is at most this (speed); boxes are mapped back.
  int max_image_side = 640;
  // Where neither cascade finds a face, the frontal one searches the image turned by this many
  // degrees either way (0: never). The cascades tolerate only some head roll, and most of the
  // faces they miss are tilted beyond it (docs/results.md, "The rotated search").
  double rotated_search_degrees = 25.0;
  // The rotated search finds more false faces than the upright one, so a fit from one of its
  // boxes counts only if its confidence (FitResult::confidence) reaches this (ImageAligner, and
  // the Tracker's re-detection): the Tracker's threshold for a lost face until 2026-12-22
  // (TrackerOptions::min_confidence, now 0.01), not tuned here.
  double rotated_min_confidence = 0.015;
  // A fit from an upright box is taken at once when its confidence reaches this. Below it the box
  // is doubted: the cascades put boxes on a nose, a mouth or an ear while missing the face itself
  // (21 of the 1,812 training photos; every such fit below 0.0105, every right one above 0.0117),
  // so the other upright boxes, the rotated search's and the HOG detector's are fitted too, and
  // the first fit that reaches it is taken, else the most confident (fit_detected_face below). The
  // Tracker's threshold for a lost face (TrackerOptions::min_confidence); 0: every upright box is
  // taken as it is.
  double upright_min_confidence = 0.01;
  // Where the upright cascades (frontal and profiles) find nothing, dlib's HOG frontal face
  // detector searches the image too, and its boxes follow the rotated search's (detect_fallbacks).
  // It finds most of the faces the cascades miss, for about 10 ms per 640-px image
  // (docs/results.md, "The HOG fallback"); its boxes are mapped to the frontal cascade's (the
  // model's box placement and start regressor learned from those). false: the cascades only, as
  // before.
  bool hog_fallback = true;
  // The HOG detector's window is 80 px: images whose longer side (after the max_image_side
  // shrink) is at most this are searched enlarged twice over, for faces of 40-80 px, at about four
  // times the time. 0 (the default): never. On the training photos enlarging the small ones (at
  // most 400 px, 42% of them) found no face more, and enlarging all of them one in 1,812, while a
  // lost face's whole-frame search at 360 x 288 took 50 ms instead of 30 (docs/results.md).
  int hog_upsample_max_side = 0;
  // After the HOG fallback, the image with its edges repeated for this fraction of its longer side
  // on every side (0: never) is searched for faces at least padded_search_min_face of its shorter
  // side, by the frontal cascade and (with hog_fallback) dlib's detector. A face that fills the
  // picture, cut by its edges or nearly, is missed by the plain searches (no window holds it
  // whole): this finds 14 of the 29 training photos' faces that no other search found, and the
  // dev photo cut by its bottom edge (docs/results.md, "Doubted boxes"). 0.5-3 ms of a lost
  // video frame for the cascade, 6-18 ms for the HOG detector (on the padded image shrunk to
  // what a large face needs). Its boxes may reach beyond the image, and count only when their fit
  // is sure (upright_min_confidence), as they are searched partly in made-up pixels.
  double padded_search_border = 0.25;
  double padded_search_min_face = 0.5;

  void validate() const;  // throws Error
};

struct FaceDetection {
  // The face's box in the image. With a rotation, the box is turned by that angle about its
  // centre (this is the box's size and centre; its sides are not the image's axes).
  cv::Rect2d box;
  enum class View { Frontal, LeftProfile, RightProfile } view = View::Frontal;
  int neighbours = 0;     // the cascade's support for the box (more is surer)
  double rotation = 0.0;  // radians, SimilarityTransform's sense; non-zero from the rotated search
  // Which detector found it: a cascade, the HOG fallback (then `view` is Frontal, `neighbours` 0,
  // and `box` is the frontal cascade's box for that face), or the padded search, the frontal
  // cascade's or dlib's over the image with its edges repeated (padded_search_border).
  enum class Source { Cascade, Hog, Padded } source = Source::Cascade;
};

class FaceDetector {
 public:
  // Throws Error naming the cascade file if it cannot be loaded.
  explicit FaceDetector(FaceDetectorOptions options = {});
  ~FaceDetector();
  FaceDetector(FaceDetector&&) noexcept;
  FaceDetector& operator=(FaceDetector&&) noexcept;

  // All faces found in an 8-bit grey image: the upright cascades' boxes, the largest first; where
  // they find none, the fallbacks' (detect_fallbacks). ImageAligner and Tracker choose among the
  // boxes by their fits (fit_detected_face), which also doubts an upright box whose fit is not
  // sure. (Not const: OpenCV's cascade and dlib's scanner keep scratch buffers; use one detector
  // per thread.)
  std::vector<FaceDetection> detect(const cv::Mat& gray);
  // The two stages of detect(), for a caller that doubts the upright boxes (fit_detected_face):
  // the upright cascades' boxes, the largest first; the rotated search's boxes, then the HOG
  // fallback's, then the padded search's, each the largest first (whatever the upright cascades
  // find).
  std::vector<FaceDetection> detect_upright(const cv::Mat& gray);
  std::vector<FaceDetection> detect_fallbacks(const cv::Mat& gray);
  // The faces near `face` (the box of a face seen a moment ago, e.g. the bounding box of a lost
  // face's landmarks): the frontal and profile cascades over that box grown by its own size on
  // each side, for faces from half to twice its size, with the crop shrunk so that such a face
  // is about 100 px across. A tenth of detect()'s work or less on a tracker's re-detection, and
  // no rotated search; empty when nothing is there (then detect() the whole image). Largest first.
  std::vector<FaceDetection> detect_near(const cv::Mat& gray, const cv::Rect2d& face);

  const FaceDetectorOptions& options() const { return options_; }

  // An image made ready for the whole-image searches: shrunk to max_image_side, equalised, and
  // the smallest face searched for in the shrunk image's pixels.
  struct PreparedImage {
    cv::Mat small, equalised;
    double shrink = 1.0;
    int min_side = 24;
  };
  PreparedImage prepare(const cv::Mat& gray) const;  // throws Error unless 8-bit grey
  std::vector<FaceDetection> detect_upright(const PreparedImage& image);
  std::vector<FaceDetection> detect_fallbacks(const PreparedImage& image);
  // The frontal cascade's boxes alone, the largest first (a tenth to a half of a complete search
  // where there is no face: the profile cascades and the fallbacks are most of that).
  std::vector<FaceDetection> detect_frontal(const PreparedImage& image);

 private:
  struct Cascades;
  FaceDetectorOptions options_;
  std::unique_ptr<Cascades> cascades_;
};

// The overlap of two boxes: the area of their intersection over that of their union, in [0, 1]
// (a rotated box as its axis-aligned size and centre).
double box_overlap(const cv::Rect2d& a, const cv::Rect2d& b);

// How much of the detector a search uses: all of it, or the frontal cascade alone (a tenth to a
// half of the time on a frame without a face), for the cheap searches between complete ones
// while a video's face is lost (TrackerOptions::complete_search_interval).
enum class FaceSearch { Complete, FrontalOnly };

// The face that a fit from a detection finds, for a still image or a tracker's fresh start:
// `fit_box(detection)` fits one box and returns a result whose confidence `confidence_of(result)`
// gives. The upright boxes are fitted in turn and the first fit that reaches
// upright_min_confidence is returned. When none does (or there are none), the fallback searches'
// boxes are fitted in turn, but not those over a doubted upright box (overlap above one half: the
// same face boxed again, less surely, whose upright fit stands for it); a rotated box's fit is
// kept only if it reaches rotated_min_confidence, a padded box's only if it reaches
// upright_min_confidence; the first that reaches upright_min_confidence is returned. Failing
// that, the most confident fit kept; empty when no box was found or kept. So a sure first box
// costs one fit, as it always did. FrontalOnly fits the frontal cascade's boxes alone.
template <class FitBox, class ConfidenceOf>
auto fit_detected_face(FaceDetector& detector, const cv::Mat& gray, FitBox&& fit_box, ConfidenceOf&& confidence_of,
                       FaceSearch search = FaceSearch::Complete) -> std::optional<decltype(fit_box(FaceDetection{}))> {
  using Result = decltype(fit_box(FaceDetection{}));
  constexpr double kSameFace = 0.5;
  const FaceDetectorOptions& options = detector.options();
  std::optional<Result> best;
  double best_confidence = -1.0;
  // Fits one box; true when its fit is sure and so the answer.
  const auto sure = [&](const FaceDetection& detection) {
    Result result = fit_box(detection);
    const double confidence = confidence_of(result);
    const bool is_sure = confidence >= options.upright_min_confidence;
    const bool kept = detection.rotation != 0.0                           ? confidence >= options.rotated_min_confidence
                      : detection.source == FaceDetection::Source::Padded ? is_sure
                                                                          : true;
    if (!kept) return false;
    if (is_sure || confidence > best_confidence) {
      best = std::move(result);
      best_confidence = confidence;
    }
    return is_sure;
  };
  const FaceDetector::PreparedImage image = detector.prepare(gray);
  const std::vector<FaceDetection> upright =
      search == FaceSearch::Complete ? detector.detect_upright(image) : detector.detect_frontal(image);
  for (const FaceDetection& detection : upright)
    if (sure(detection)) return best;
  if (search == FaceSearch::FrontalOnly) return best;
  for (const FaceDetection& detection : detector.detect_fallbacks(image)) {
    const bool boxed_upright = std::any_of(upright.begin(), upright.end(), [&](const FaceDetection& u) {
      return box_overlap(u.box, detection.box) > kSameFace;
    });
    if (!boxed_upright && sure(detection)) return best;
  }
  return best;
}

}  // namespace facetrack
