#include "facetrack/face_detector.hpp"

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "facetrack/error.hpp"

namespace facetrack {

void FaceDetectorOptions::validate() const {
  if (frontal_cascade.empty()) throw Error("face detector: no frontal cascade given");
  if (!(scale_factor > 1.0 && scale_factor < 2.0)) throw Error("face detector: scale_factor must be in (1, 2)");
  if (min_neighbours < 0) throw Error("face detector: min_neighbours must be >= 0");
  if (!(min_face_fraction > 0.0 && min_face_fraction < 1.0))
    throw Error("face detector: min_face_fraction must be in (0, 1)");
  if (max_image_side < 64) throw Error("face detector: max_image_side must be >= 64");
}

struct FaceDetector::Cascades {
  cv::CascadeClassifier frontal;
  cv::CascadeClassifier profile;
};

namespace {

void load_cascade(cv::CascadeClassifier& cascade, const std::filesystem::path& path) {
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

std::vector<FaceDetection> FaceDetector::detect(const cv::Mat& gray) {
  if (gray.empty() || gray.type() != CV_8U) throw Error("face detector: the image must be 8-bit grey");
  const double shrink = std::min(1.0, options_.max_image_side / static_cast<double>(std::max(gray.cols, gray.rows)));
  cv::Mat small;
  if (shrink < 1.0)
    cv::resize(gray, small, cv::Size(), shrink, shrink, cv::INTER_AREA);
  else
    small = gray;
  cv::Mat equalised;
  cv::equalizeHist(small, equalised);
  const int min_side = std::max(24, static_cast<int>(options_.min_face_fraction * std::min(small.cols, small.rows)));
  const cv::Size min_size(min_side, min_side);

  std::vector<FaceDetection> found;
  auto run = [&](cv::CascadeClassifier& cascade, const cv::Mat& image, FaceDetection::View view, bool mirrored) {
    std::vector<cv::Rect> boxes;
    std::vector<int> neighbours;
    cascade.detectMultiScale(image, boxes, neighbours, options_.scale_factor, options_.min_neighbours, 0, min_size);
    for (std::size_t k = 0; k < boxes.size(); ++k) {
      cv::Rect2d box = boxes[k];
      if (mirrored) box.x = image.cols - box.x - box.width;
      found.push_back(
          {cv::Rect2d(box.x / shrink, box.y / shrink, box.width / shrink, box.height / shrink), view, neighbours[k]});
    }
  };
  run(cascades_->frontal, equalised, FaceDetection::View::Frontal, false);
  if (found.empty() && !cascades_->profile.empty()) {
    // OpenCV's profile cascade finds faces turned to the image's left; the mirror gives the others.
    run(cascades_->profile, equalised, FaceDetection::View::LeftProfile, false);
    cv::Mat flipped;
    cv::flip(equalised, flipped, 1);
    run(cascades_->profile, flipped, FaceDetection::View::RightProfile, true);
  }
  std::sort(found.begin(), found.end(),
            [](const FaceDetection& a, const FaceDetection& b) { return a.box.area() > b.box.area(); });
  return found;
}

}  // namespace facetrack
