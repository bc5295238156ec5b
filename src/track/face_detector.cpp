#include "facetrack/track/face_detector.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "facetrack/core/error.hpp"
#include "hog_face_detector.hpp"

namespace facetrack {

void FaceDetectorOptions::validate() const {
  if (frontal_cascade.empty()) throw Error("face detector: no frontal cascade given");
  if (!(scale_factor > 1.0 && scale_factor < 2.0)) throw Error("face detector: scale_factor must be in (1, 2)");
  if (min_neighbours < 0) throw Error("face detector: min_neighbours must be >= 0");
  if (!(min_face_fraction > 0.0 && min_face_fraction < 1.0))
    throw Error("face detector: min_face_fraction must be in (0, 1)");
  if (max_image_side < 64) throw Error("face detector: max_image_side must be >= 64");
  if (!(rotated_search_degrees >= 0.0 && rotated_search_degrees <= 90.0))
    throw Error("face detector: rotated_search_degrees must be in [0, 90]");
  if (!(rotated_min_confidence >= 0.0 && rotated_min_confidence <= 1.0))
    throw Error("face detector: rotated_min_confidence must be in [0, 1]");
  if (!(upright_min_confidence >= 0.0 && upright_min_confidence <= 1.0))
    throw Error("face detector: upright_min_confidence must be in [0, 1]");
  if (hog_upsample_max_side < 0) throw Error("face detector: hog_upsample_max_side must be >= 0");
  if (!(padded_search_border >= 0.0 && padded_search_border <= 1.0))
    throw Error("face detector: padded_search_border must be in [0, 1]");
  if (!(padded_search_min_face > 0.0 && padded_search_min_face <= 2.0))
    throw Error("face detector: padded_search_min_face must be in (0, 2]");
}

struct FaceDetector::Cascades {
  cv::CascadeClassifier frontal;
  cv::CascadeClassifier profile;
  std::unique_ptr<HogFaceDetector> hog;

  // Made on first use: most images never need it, and unpacking dlib's detector takes 0.26 s of
  // processor time.
  HogFaceDetector& hog_detector() {
    if (!hog) hog = std::make_unique<HogFaceDetector>();
    return *hog;
  }
};

namespace {

void load_cascade(cv::CascadeClassifier& cascade, const std::filesystem::path& path) {
  // Checked first: OpenCV would also log its own error line for a missing file.
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw Error(path.string() + ": no such face detector cascade file (install opencv-data)");
  bool ok = false;
  try {
    ok = cascade.load(path.string());
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) throw Error(path.string() + ": cannot load the face detector cascade (install opencv-data)");
}

}  // namespace

FaceDetector::FaceDetector(FaceDetectorOptions options)
    : options_(std::move(options)), cascades_(std::make_unique<Cascades>()) {
  options_.validate();
  load_cascade(cascades_->frontal, options_.frontal_cascade);
  if (!options_.profile_cascade.empty()) load_cascade(cascades_->profile, options_.profile_cascade);
}

FaceDetector::~FaceDetector() = default;
FaceDetector::FaceDetector(FaceDetector&&) noexcept = default;
FaceDetector& FaceDetector::operator=(FaceDetector&&) noexcept = default;

namespace {

// Where a search runs: an equalised image (the whole frame or a crop of it, shrunk), the face
// sizes searched for in it, and how its boxes map back to the original image (x / shrink + offset).
struct Search {
  cv::Mat equalised;
  cv::Size min_size, max_size;  // max_size empty: no limit
  double shrink = 1.0;
  cv::Point2d offset;
};

// `gray`'s pixels in `region`, shrunk by `shrink` (< 1: INTER_AREA).
cv::Mat shrunk(const cv::Mat& gray, const cv::Rect& region, double shrink) {
  if (!(shrink < 1.0)) return gray(region);
  cv::Mat small;
  cv::resize(gray(region), small, cv::Size(), shrink, shrink, cv::INTER_AREA);
  return small;
}

// `gray`'s pixels in `region`, shrunk by `shrink` and histogram-equalised (the cascades' input).
cv::Mat shrunk_and_equalised(const cv::Mat& gray, const cv::Rect& region, double shrink) {
  cv::Mat equalised;
  cv::equalizeHist(shrunk(gray, region, shrink), equalised);
  return equalised;
}

// One cascade over `image` (the search's image, or its mirror when `mirrored`), its boxes mapped
// back to the original image.
void run_cascade(cv::CascadeClassifier& cascade, const cv::Mat& image, const Search& search,
                 const FaceDetectorOptions& options, FaceDetection::View view, bool mirrored,
                 std::vector<FaceDetection>& found) {
  std::vector<cv::Rect> boxes;
  std::vector<int> neighbours;
  cascade.detectMultiScale(image, boxes, neighbours, options.scale_factor, options.min_neighbours, 0, search.min_size,
                           search.max_size);
  for (std::size_t k = 0; k < boxes.size(); ++k) {
    cv::Rect2d box = boxes[k];
    if (mirrored) box.x = image.cols - box.x - box.width;
    found.push_back({cv::Rect2d(box.x / search.shrink + search.offset.x, box.y / search.shrink + search.offset.y,
                                box.width / search.shrink, box.height / search.shrink),
                     view, neighbours[k]});
  }
}

// The upright search: the frontal cascade, and where it finds nothing the profile cascade on the
// image and on its mirror (OpenCV's profile cascade finds faces turned to the image's left; the
// mirror gives the others).
void search_upright(cv::CascadeClassifier& frontal, cv::CascadeClassifier& profile, const Search& search,
                    const FaceDetectorOptions& options, std::vector<FaceDetection>& found) {
  run_cascade(frontal, search.equalised, search, options, FaceDetection::View::Frontal, false, found);
  if (!found.empty() || profile.empty()) return;
  run_cascade(profile, search.equalised, search, options, FaceDetection::View::LeftProfile, false, found);
  cv::Mat flipped;
  cv::flip(search.equalised, flipped, 1);
  run_cascade(profile, flipped, search, options, FaceDetection::View::RightProfile, true, found);
}

// The frontal cascade on the search's image turned by `degrees` about its centre (onto a canvas
// that holds all of it); each box's centre is mapped back and its size kept, its sides turned.
void search_rotated(cv::CascadeClassifier& frontal, const Search& search, double degrees,
                    const FaceDetectorOptions& options, std::vector<FaceDetection>& found) {
  const cv::Mat& image = search.equalised;
  const cv::Point2f centre(0.5f * static_cast<float>(image.cols - 1), 0.5f * static_cast<float>(image.rows - 1));
  const cv::Rect2f bounds =
      cv::RotatedRect(centre, cv::Size2f(image.size()), static_cast<float>(degrees)).boundingRect2f();
  cv::Mat turn = cv::getRotationMatrix2D(centre, degrees, 1.0);
  turn.at<double>(0, 2) += 0.5 * bounds.width - centre.x;
  turn.at<double>(1, 2) += 0.5 * bounds.height - centre.y;
  cv::Mat turned;
  cv::warpAffine(image, turned, turn, cv::Size(cvCeil(bounds.width), cvCeil(bounds.height)), cv::INTER_LINEAR,
                 cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::Mat back;
  cv::invertAffineTransform(turn, back);
  std::vector<cv::Rect> boxes;
  std::vector<int> neighbours;
  frontal.detectMultiScale(turned, boxes, neighbours, options.scale_factor, options.min_neighbours, 0, search.min_size);
  for (std::size_t k = 0; k < boxes.size(); ++k) {
    const double cx = boxes[k].x + 0.5 * boxes[k].width, cy = boxes[k].y + 0.5 * boxes[k].height;
    const double x = back.at<double>(0, 0) * cx + back.at<double>(0, 1) * cy + back.at<double>(0, 2);
    const double y = back.at<double>(1, 0) * cx + back.at<double>(1, 1) * cy + back.at<double>(1, 2);
    const double w = boxes[k].width / search.shrink, h = boxes[k].height / search.shrink;
    FaceDetection d;
    d.box = cv::Rect2d(x / search.shrink - 0.5 * w, y / search.shrink - 0.5 * h, w, h);
    d.neighbours = neighbours[k];
    d.rotation = std::atan2(back.at<double>(1, 0), back.at<double>(0, 0));
    found.push_back(d);
  }
}

// The box the frontal cascade gives for the face that dlib's HOG detector boxes as `hog`: the
// model's box placements (FaceInitialiser) and its start regressor learned from the cascade's
// boxes. Measured by `bench_detector --calibrate --list data/300w-train-fit.txt` on the 1,552
// training faces both find (docs/results.md, "The HOG fallback"): the cascade's box is 1.100
// times as wide (median 1.097, sd 0.118), its centre 0.082 HOG widths higher (sd 0.048) and
// 0.000 to the side (sd 0.038). Both boxes are square.
cv::Rect2d cascade_box_from_hog(const cv::Rect2d& hog) {
  constexpr double kScale = 1.100, kCentreUp = 0.082;  // per HOG box width
  const double side = kScale * hog.width;
  const double cx = hog.x + 0.5 * hog.width, cy = hog.y + 0.5 * hog.height - kCentreUp * hog.width;
  return {cx - 0.5 * side, cy - 0.5 * side, side, side};
}

// dlib's HOG frontal detector on the shrunk, unequalised image (it was trained on plain images),
// enlarged once if it is at most hog_upsample_max_side; its boxes in the frontal cascade's
// convention, mapped back to the original image.
void search_hog(HogFaceDetector& hog, const cv::Mat& small, const Search& search, const FaceDetectorOptions& options,
                std::vector<FaceDetection>& found) {
  const int upsample = std::max(small.cols, small.rows) <= options.hog_upsample_max_side ? 1 : 0;
  for (const HogFace& face : hog.detect(small, upsample)) {
    const cv::Rect2d box = cascade_box_from_hog(face.box);
    if (box.width < search.min_size.width) continue;  // smaller than the cascades look for
    FaceDetection d;
    d.box =
        cv::Rect2d(box.x / search.shrink, box.y / search.shrink, box.width / search.shrink, box.height / search.shrink);
    d.source = FaceDetection::Source::Hog;
    found.push_back(d);
  }
}

void sort_largest_first(std::vector<FaceDetection>& found) {
  std::sort(found.begin(), found.end(),
            [](const FaceDetection& a, const FaceDetection& b) { return a.box.area() > b.box.area(); });
}

// The image with a border of `border` times its longer side on every side (its edges repeated),
// searched for faces at least `min_fraction` of its shorter side: by the frontal cascade (on the
// equalised image), then, with the HOG fallback, by dlib's detector (on the plain one). A face that
// fills the picture, cut by its edges, has no window of the plain image that holds it whole.
// Boxes are mapped back to the original image, and may reach beyond it.
void search_padded(cv::CascadeClassifier& frontal, HogFaceDetector* hog, const cv::Mat& small, const Search& search,
                   double border, double min_fraction, const FaceDetectorOptions& options,
                   std::vector<FaceDetection>& found) {
  const int pad = static_cast<int>(std::lround(border * std::max(small.cols, small.rows)));
  const cv::Point2d offset(-pad / search.shrink, -pad / search.shrink);
  const int min_side =
      std::max(search.min_size.width, static_cast<int>(min_fraction * std::min(small.cols, small.rows)));
  cv::Mat padded;
  cv::copyMakeBorder(search.equalised, padded, pad, pad, pad, pad, cv::BORDER_REPLICATE);
  const Search padded_search{padded, cv::Size(min_side, min_side), cv::Size(), search.shrink, offset};
  std::vector<FaceDetection> boxes;
  run_cascade(frontal, padded, padded_search, options, FaceDetection::View::Frontal, false, boxes);
  sort_largest_first(boxes);
  if (hog) {
    // Shrunk so that the smallest face searched for is about 90 px, just over the HOG window's
    // 80: the detector's time goes with the pixels, and it needs no more for a large face.
    cv::Mat plain;
    cv::copyMakeBorder(small, plain, pad, pad, pad, pad, cv::BORDER_REPLICATE);
    const double scale = std::min(1.0, 90.0 / min_side);
    if (scale < 1.0) cv::resize(plain, plain, cv::Size(), scale, scale, cv::INTER_AREA);
    const int hog_min_side = static_cast<int>(min_side * scale);
    const Search hog_search{plain, cv::Size(hog_min_side, hog_min_side), cv::Size(), search.shrink * scale, offset};
    std::vector<FaceDetection> hog_boxes;
    search_hog(*hog, plain, hog_search, options, hog_boxes);  // mapped by the shrinks, not the offset
    sort_largest_first(hog_boxes);
    for (FaceDetection& d : hog_boxes) {
      d.box.x += offset.x;
      d.box.y += offset.y;
      boxes.push_back(d);
    }
  }
  for (FaceDetection& d : boxes) d.source = FaceDetection::Source::Padded;
  found.insert(found.end(), boxes.begin(), boxes.end());
}

}  // namespace

std::vector<FaceDetection> FaceDetector::detect_near(const cv::Mat& gray, const cv::Rect2d& face) {
  if (gray.empty() || gray.type() != CV_8U) throw Error("face detector: the image must be 8-bit grey");
  const double side = std::max(face.width, face.height);
  if (!(side >= 1.0) || !std::isfinite(face.x) || !std::isfinite(face.y)) return {};
  const cv::Rect2d grown(face.x - side, face.y - side, face.width + 2.0 * side, face.height + 2.0 * side);
  const cv::Rect crop = cv::Rect(cvFloor(grown.x), cvFloor(grown.y), cvCeil(grown.width), cvCeil(grown.height)) &
                        cv::Rect(0, 0, gray.cols, gray.rows);
  // The cascades' smallest window is 20-24 px: the face searched for at 50-200 px after shrinking.
  constexpr double kSearchedSide = 100.0;
  const double shrink = std::min(1.0, kSearchedSide / side);
  const int min_side = std::max(24, static_cast<int>(0.5 * side * shrink));
  const int max_side = static_cast<int>(std::ceil(2.0 * side * shrink));
  if (crop.width < min_side / shrink || crop.height < min_side / shrink) return {};
  const Search search{shrunk_and_equalised(gray, crop, shrink), cv::Size(min_side, min_side),
                      cv::Size(max_side, max_side), shrink, cv::Point2d(crop.x, crop.y)};
  std::vector<FaceDetection> found;
  search_upright(cascades_->frontal, cascades_->profile, search, options_, found);
  sort_largest_first(found);
  return found;
}

FaceDetector::PreparedImage FaceDetector::prepare(const cv::Mat& gray) const {
  if (gray.empty() || gray.type() != CV_8U) throw Error("face detector: the image must be 8-bit grey");
  PreparedImage image;
  image.shrink = std::min(1.0, options_.max_image_side / static_cast<double>(std::max(gray.cols, gray.rows)));
  image.small = shrunk(gray, cv::Rect(0, 0, gray.cols, gray.rows), image.shrink);
  cv::equalizeHist(image.small, image.equalised);
  image.min_side =
      std::max(24, static_cast<int>(options_.min_face_fraction * std::min(image.small.cols, image.small.rows)));
  return image;
}

namespace {

Search whole_image_search(const FaceDetector::PreparedImage& image) {
  return {image.equalised, cv::Size(image.min_side, image.min_side), cv::Size(), image.shrink, {}};
}

}  // namespace

std::vector<FaceDetection> FaceDetector::detect_upright(const PreparedImage& image) {
  std::vector<FaceDetection> found;
  search_upright(cascades_->frontal, cascades_->profile, whole_image_search(image), options_, found);
  sort_largest_first(found);
  return found;
}

std::vector<FaceDetection> FaceDetector::detect_frontal(const PreparedImage& image) {
  std::vector<FaceDetection> found;
  run_cascade(cascades_->frontal, image.equalised, whole_image_search(image), options_, FaceDetection::View::Frontal,
              false, found);
  sort_largest_first(found);
  return found;
}

std::vector<FaceDetection> FaceDetector::detect_fallbacks(const PreparedImage& image) {
  const Search search = whole_image_search(image);
  std::vector<FaceDetection> found;
  if (options_.rotated_search_degrees > 0.0)
    for (double degrees : {options_.rotated_search_degrees, -options_.rotated_search_degrees})
      search_rotated(cascades_->frontal, search, degrees, options_, found);
  sort_largest_first(found);
  if (options_.hog_fallback) {
    // After the rotated search's boxes: a confident fit from one of those beat the HOG boxes
    // first on the dev and training faces (docs/results.md, "The HOG fallback").
    std::vector<FaceDetection> hog;
    search_hog(cascades_->hog_detector(), image.small, search, options_, hog);
    sort_largest_first(hog);
    found.insert(found.end(), hog.begin(), hog.end());
  }
  if (options_.padded_search_border > 0.0) {
    // Its cascade's boxes, the largest first, then its HOG boxes.
    search_padded(cascades_->frontal, options_.hog_fallback ? &cascades_->hog_detector() : nullptr, image.small, search,
                  options_.padded_search_border, options_.padded_search_min_face, options_, found);
  }
  return found;
}

std::vector<FaceDetection> FaceDetector::detect_upright(const cv::Mat& gray) {
  return detect_upright(prepare(gray));
}

std::vector<FaceDetection> FaceDetector::detect_fallbacks(const cv::Mat& gray) {
  return detect_fallbacks(prepare(gray));
}

double box_overlap(const cv::Rect2d& a, const cv::Rect2d& b) {
  const double shared = (a & b).area();
  const double either = a.area() + b.area() - shared;
  return either > 0.0 ? shared / either : 0.0;
}

std::vector<FaceDetection> FaceDetector::detect(const cv::Mat& gray) {
  const PreparedImage image = prepare(gray);
  std::vector<FaceDetection> found = detect_upright(image);
  return found.empty() ? detect_fallbacks(image) : found;
}

}  // namespace facetrack
