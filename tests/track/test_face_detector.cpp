// The face detector's rotated search for tilted heads, the box placement that turns with it, the
// HOG fallback, and the padded search for a face that fills the picture.

#include <catch2/catch.hpp>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "facetrack/core/evaluation.hpp"
#include "facetrack/core/image.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/track/face_detector.hpp"
#include "facetrack/track/face_initialiser.hpp"
#include "facetrack/track/image_aligner.hpp"
#include "facetrack/track/tracker.hpp"
#include "hog_face_detector.hpp"
#include "test_data.hpp"
#include "track_photo.hpp"

using namespace facetrack;

namespace {

constexpr double kPi = 3.14159265358979323846;

// `image` turned by `degrees` (OpenCV's sense: counter-clockwise as seen) onto a canvas that
// holds all of it, and the affine map from the image to the canvas.
std::pair<cv::Mat, cv::Mat> turned(const cv::Mat& image, double degrees) {
  const cv::Point2f centre(0.5f * (image.cols - 1), 0.5f * (image.rows - 1));
  const cv::Rect2f bounds =
      cv::RotatedRect(centre, cv::Size2f(image.size()), static_cast<float>(degrees)).boundingRect2f();
  cv::Mat map = cv::getRotationMatrix2D(centre, degrees, 1.0);
  map.at<double>(0, 2) += 0.5 * bounds.width - centre.x;
  map.at<double>(1, 2) += 0.5 * bounds.height - centre.y;
  cv::Mat out;
  cv::warpAffine(image, out, map, cv::Size(cvCeil(bounds.width), cvCeil(bounds.height)), cv::INTER_LINEAR,
                 cv::BORDER_REPLICATE);
  return {out, map};
}

Eigen::Vector2d apply(const cv::Mat& map, const Eigen::Vector2d& p) {
  return {map.at<double>(0, 0) * p.x() + map.at<double>(0, 1) * p.y() + map.at<double>(0, 2),
          map.at<double>(1, 0) * p.x() + map.at<double>(1, 1) * p.y() + map.at<double>(1, 2)};
}

}  // namespace

TEST_CASE("face detector: a head tilted beyond the cascade's reach is found by the rotated search", "[shared]") {
  FACETRACK_REQUIRE_SHARED(image_path, "data/300w-train/lfpw_trainset_image_0012.jpg");
  FACETRACK_REQUIRE_SHARED(pts_path, "data/300w-train/lfpw_trainset_image_0012.pts");
  const cv::Mat upright = read_gray_image(image_path);
  const Shape2D truth = read_pts(pts_path);
  const Eigen::Vector2d face_centre = truth.colwise().mean().transpose();

  FaceDetector detector;
  const auto found_upright = detector.detect(upright);
  REQUIRE_FALSE(found_upright.empty());
  CHECK(found_upright.front().rotation == 0.0);

  // The face's own roll (the eye line's angle, y down), so that the turned face's is known.
  const Eigen::RowVector2d eye_line = truth.row(ibug68::kLeftEyeOuter) - truth.row(ibug68::kRightEyeOuter);
  const double roll = std::atan2(eye_line.y(), eye_line.x()) * 180.0 / kPi;
  for (double target : {35.0, -35.0}) {
    // Turning the image by d degrees (counter-clockwise as seen) turns the face by -d.
    const double degrees = roll - target;
    INFO("face roll " << roll << " degrees, turned to " << target);
    const auto [image, map] = turned(upright, degrees);
    const Eigen::Vector2d centre = apply(map, face_centre);

    FaceDetectorOptions no_search;  // the upright cascades alone (dlib's HOG detector finds it)
    no_search.rotated_search_degrees = 0.0;
    no_search.hog_fallback = false;
    const auto without = FaceDetector(no_search).detect(image);
    for (const auto& d : without) CHECK_FALSE(d.box.contains({centre.x(), centre.y()}));  // the cascade misses it

    const auto with = detector.detect(image);
    REQUIRE_FALSE(with.empty());
    const FaceDetection& d = with.front();
    const Eigen::Vector2d box_centre(d.box.x + 0.5 * d.box.width, d.box.y + 0.5 * d.box.height);
    CHECK((box_centre - centre).norm() < 0.25 * d.box.width);
    CHECK(std::abs(d.rotation - target * kPi / 180.0) < 15.0 * kPi / 180.0);
  }
}

TEST_CASE("face initialiser: the placement in a rotated box turns with it about the box's centre") {
  const BoxPlacement placement{0.01, 0.5, 0.6, 100};
  const FaceInitialiser initialiser(placement, BoxPlacement{}, 1.0);
  FaceDetection upright;
  upright.box = cv::Rect2d(100, 200, 80, 80);
  const ShapeParameters a = initialiser.initial(upright);
  CHECK(a.pose.rotation() == Approx(0.0));
  CHECK(a.pose.tx == Approx(140.0));
  CHECK(a.pose.ty == Approx(248.0));  // 0.6 of the height down

  FaceDetection tilted = upright;
  tilted.rotation = 0.5;
  const ShapeParameters b = initialiser.initial(tilted);
  CHECK(b.pose.rotation() == Approx(0.5));
  CHECK(b.pose.scale() == Approx(a.pose.scale()));
  // The face's centre, 8 px below the box's centre when upright, turned by 0.5 rad about it.
  CHECK(b.pose.tx == Approx(140.0 - 8.0 * std::sin(0.5)));
  CHECK(b.pose.ty == Approx(240.0 + 8.0 * std::cos(0.5)));
}

TEST_CASE("face initialiser: a placement of (nearly) zero scale in a model file is refused as corrupt") {
  const BoxPlacement good{0.01, 0.5, 0.55, 100};
  for (const BoxPlacement bad :
       {BoxPlacement{1.2e-311, 0.5, 0.5, 100}, BoxPlacement{0.01, 1e9, 0.5, 100}, BoxPlacement{-0.01, 0.5, 0.5, 100}}) {
    ModelFile file;
    FaceInitialiser(bad, {}, 0.9).write(file);
    CHECK_THROWS_WITH(FaceInitialiser::read(file), Catch::Contains("corrupt"));
  }
  ModelFile file;
  FaceInitialiser(good, {}, 0.9).write(file);  // an unused profile placement is fine
  CHECK(FaceInitialiser::read(file).frontal().scale_per_width == 0.01);
}

TEST_CASE("face detector: the search near a face seen a moment ago finds it there, and nothing elsewhere", "[shared]") {
  FACETRACK_REQUIRE_SHARED(image_path, "data/300w-train/lfpw_trainset_image_0012.jpg");
  FACETRACK_REQUIRE_SHARED(pts_path, "data/300w-train/lfpw_trainset_image_0012.pts");
  const cv::Mat gray = read_gray_image(image_path);
  const Shape2D truth = read_pts(pts_path);
  // The landmarks' box, as the tracker keeps it, moved a little as a face between frames moves.
  const Eigen::Vector2d low = truth.colwise().minCoeff(), high = truth.colwise().maxCoeff();
  const cv::Rect2d landmarks_box(low.x() + 0.1 * (high.x() - low.x()), low.y(), high.x() - low.x(), high.y() - low.y());
  const Eigen::Vector2d centre = truth.colwise().mean().transpose();

  FaceDetector detector;
  const auto near = detector.detect_near(gray, landmarks_box);
  REQUIRE_FALSE(near.empty());
  const FaceDetection& d = near.front();
  const Eigen::Vector2d box_centre(d.box.x + 0.5 * d.box.width, d.box.y + 0.5 * d.box.height);
  CHECK((box_centre - centre).norm() < 0.25 * d.box.width);
  // The same face as the whole-image search's, in the image's coordinates (not the crop's).
  const auto whole = detector.detect(gray);
  REQUIRE_FALSE(whole.empty());
  CHECK((d.box & whole.front().box).area() > 0.5 * whole.front().box.area());

  // A box far from the face (a corner of the image, the face's size), and degenerate boxes.
  const double side = std::max(landmarks_box.width, landmarks_box.height);
  const cv::Mat blank(gray.size(), CV_8U, cv::Scalar(128));
  CHECK(detector.detect_near(blank, landmarks_box).empty());
  CHECK(detector.detect_near(gray, cv::Rect2d(-10.0 * side, -10.0 * side, side, side)).empty());
  CHECK(detector.detect_near(gray, cv::Rect2d(10, 10, 0, 0)).empty());
  CHECK(detector.detect_near(gray, cv::Rect2d(std::nan(""), 10, 50, 50)).empty());
}

TEST_CASE("face detector: dlib's HOG fallback finds a face the cascades miss, in the cascade's box convention",
          "[shared]") {
  // A face that neither the upright cascades nor the rotated search find (the baseline's miss
  // on the dev split, docs/results.md "The HOG fallback").
  FACETRACK_REQUIRE_SHARED(image_path, "data/300w-train/helen_trainset_2008481784_1.jpg");
  FACETRACK_REQUIRE_SHARED(pts_path, "data/300w-train/helen_trainset_2008481784_1.pts");
  const cv::Mat gray = read_gray_image(image_path);
  const Shape2D truth = read_pts(pts_path);

  FaceDetectorOptions cascades_only;
  cascades_only.hog_fallback = false;
  cascades_only.padded_search_border = 0.0;
  const auto without = FaceDetector(cascades_only).detect(gray);
  CHECK(match_detection(without, truth) < 0);
  for (const auto& d : without) CHECK(d.source == FaceDetection::Source::Cascade);

  const auto with = FaceDetector().detect(gray);
  const int k = match_detection(with, truth);
  REQUIRE(k >= 0);
  const FaceDetection& d = with[static_cast<std::size_t>(k)];
  CHECK(d.source == FaceDetection::Source::Hog);
  CHECK(d.view == FaceDetection::View::Frontal);
  CHECK(d.rotation == 0.0);

  // Mapped to the frontal cascade's box, the shipped model's placement (learned from that
  // cascade's boxes) puts the mean shape on the face at about its scale, and the still-image fit
  // from it does not fail (the NME bar of every accuracy figure, 8%).
  const FaceModel& model = testing::shipped_model();
  const SimilarityTransform start = model.initialiser.initial(d).pose;
  const SimilarityTransform target = align_similarity(model.shape.mean_shape(), truth);
  CHECK(std::abs(start.scale() / target.scale() - 1.0) < 0.15);
  CHECK(inter_ocular_nme(ImageAligner(model).align_in_box(gray, d).fit.shape, truth) < 0.08);
  // and nearer the face than dlib's own box, unmapped, would put it (the image is under 640 px:
  // the detector searched it as it is).
  REQUIRE(std::max(gray.cols, gray.rows) <= FaceDetectorOptions{}.max_image_side);
  std::vector<FaceDetection> raw;
  for (const HogFace& face : HogFaceDetector().detect(gray, 0)) raw.push_back({face.box});
  const int r = match_detection(raw, truth);
  REQUIRE(r >= 0);
  const SimilarityTransform raw_start = model.initialiser.initial(raw[static_cast<std::size_t>(r)]).pose;
  const auto scale_error = [&](const SimilarityTransform& s) { return std::abs(std::log(s.scale() / target.scale())); };
  const auto centre_error = [&](const SimilarityTransform& s) {
    return std::hypot(s.tx - target.tx, s.ty - target.ty);
  };
  INFO("scale error mapped " << scale_error(start) << ", unmapped " << scale_error(raw_start) << "; centre error "
                             << centre_error(start) << " px, unmapped " << centre_error(raw_start) << " px");
  CHECK(scale_error(start) < scale_error(raw_start));
  CHECK(centre_error(start) < centre_error(raw_start));

  // The tracker finds it too (on its first frame, by the whole-image search), and not without.
  Tracker tracker(model);
  CHECK(tracker.track(gray).success());
  TrackerOptions without_hog;
  without_hog.detector.hog_fallback = false;
  without_hog.detector.padded_search_border = 0.0;
  CHECK_FALSE(Tracker(model, without_hog).track(gray).success());
}

TEST_CASE("face detector: a face that fills the picture, cut by its edge, is found by the padded search", "[shared]") {
  // A dev photo whose face runs off the bottom edge: the only upright box is on the nose, and
  // neither the rotated search nor dlib's detector finds the face.
  const auto photo = testing::shared_photo("helen_trainset_1156177278_1");
  if (!photo) return;
  REQUIRE(photo->truth.col(1).maxCoeff() > photo->gray.rows - 2);  // the chin at the edge
  FaceDetectorOptions unpadded;
  unpadded.padded_search_border = 0.0;
  FaceDetector plain(unpadded);
  CHECK(match_detection(plain.detect_upright(photo->gray), photo->truth) < 0);
  CHECK(match_detection(plain.detect_fallbacks(photo->gray), photo->truth) < 0);

  FaceDetector detector;
  const auto fallbacks = detector.detect_fallbacks(photo->gray);
  const int k = match_detection(fallbacks, photo->truth);
  REQUIRE(k >= 0);
  const FaceDetection& found = fallbacks[static_cast<std::size_t>(k)];
  CHECK(found.source == FaceDetection::Source::Padded);
  CHECK(found.box.br().y > photo->gray.rows);  // it reaches beyond the picture, as the face does
  // The aligner doubts the nose's box, and the fit from the padded box finds the face.
  const FaceModel& model = testing::shipped_model();
  const ImageAlignment alignment = ImageAligner(model).align(photo->gray);
  REQUIRE(alignment.found);
  CHECK(alignment.detection.source == FaceDetection::Source::Padded);
  CHECK(inter_ocular_nme(alignment.fit.shape, photo->truth) < 0.08);
  // So does a fresh tracker on its first frame.
  Tracker tracker(model);
  const TrackedFrame frame = tracker.track(photo->gray);
  REQUIRE(frame.success());
  CHECK(inter_ocular_nme(frame.shape, photo->truth) < 0.08);

  // A training photo whose face no cascade finds, even padded, and dlib's detector only padded.
  const auto hog_only = testing::shared_photo("afw_2118625994_1");
  REQUIRE(hog_only);
  CHECK(match_detection(plain.detect_upright(hog_only->gray), hog_only->truth) < 0);
  CHECK(match_detection(plain.detect_fallbacks(hog_only->gray), hog_only->truth) < 0);
  FaceDetectorOptions padded_cascade_only;
  padded_cascade_only.hog_fallback = false;
  CHECK(match_detection(FaceDetector(padded_cascade_only).detect_fallbacks(hog_only->gray), hog_only->truth) < 0);
  const auto padded = detector.detect_fallbacks(hog_only->gray);
  const int h = match_detection(padded, hog_only->truth);
  REQUIRE(h >= 0);
  CHECK(padded[static_cast<std::size_t>(h)].source == FaceDetection::Source::Padded);
  CHECK(inter_ocular_nme(ImageAligner(model).align(hog_only->gray).fit.shape, hog_only->truth) < 0.08);

  FaceDetectorOptions bad;
  bad.padded_search_border = -0.1;
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("padded_search_border"));
  bad = FaceDetectorOptions{};
  bad.upright_min_confidence = 1.5;
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("upright_min_confidence"));
}

TEST_CASE("face detector: without the HOG fallback, and where the cascades find the face, it is as before",
          "[shared]") {
  const auto photo = testing::frontal_photo();
  if (!photo) return;
  FaceDetectorOptions cascades_only;
  cascades_only.hog_fallback = false;
  const auto before = FaceDetector(cascades_only).detect(photo->gray);
  const auto now = FaceDetector().detect(photo->gray);
  REQUIRE_FALSE(before.empty());
  REQUIRE(now.size() == before.size());
  for (std::size_t i = 0; i < now.size(); ++i) {
    CHECK(now[i].box == before[i].box);
    CHECK(now[i].source == FaceDetection::Source::Cascade);
  }
  // A blank image, where every stage runs: no false face from the HOG stage.
  const cv::Mat blank(photo->gray.size(), CV_8U, cv::Scalar(128));
  CHECK(FaceDetector().detect(blank).empty());
  CHECK(FaceDetector(cascades_only).detect(blank).empty());

  FaceDetectorOptions bad;
  bad.hog_upsample_max_side = -1;
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("hog_upsample_max_side"));
}
