#include "facetrack/track/face_initialiser.hpp"

#include <omp.h>
#include <algorithm>
#include <atomic>
#include <cmath>

#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"

namespace facetrack {

namespace {
double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}
}  // namespace

FaceInitialiser::FaceInitialiser(BoxPlacement frontal, BoxPlacement profile, double training_detection_rate)
    : frontal_(frontal), profile_(profile), detection_rate_(training_detection_rate) {}

ShapeParameters FaceInitialiser::initial(const FaceDetection& detection) const {
  BoxPlacement placement = frontal_;
  if (detection.view != FaceDetection::View::Frontal && profile_.samples > 0) {
    placement = profile_;
    if (detection.view == FaceDetection::View::RightProfile) placement.centre_x = 1.0 - placement.centre_x;
  }
  const cv::Rect2d& box = detection.box;
  ShapeParameters p;
  p.pose = {placement.scale_per_width * box.width, 0.0, box.x + placement.centre_x * box.width,
            box.y + placement.centre_y * box.height};
  if (detection.rotation != 0.0) {
    // A box from the rotated search: the placement turned with it about the box's centre.
    const Eigen::Vector2d centre(box.x + 0.5 * box.width, box.y + 0.5 * box.height);
    const SimilarityTransform about_origin = SimilarityTransform::from_scale_rotation(1.0, detection.rotation, 0, 0);
    const Eigen::Vector2d moved = about_origin.apply(centre);
    const SimilarityTransform turn{about_origin.a, about_origin.b, centre.x() - moved.x(), centre.y() - moved.y()};
    p.pose = turn * p.pose;
  }
  return p;  // params empty: the fitter starts from the mean
}

int match_detection(const std::vector<FaceDetection>& detections, const Shape2D& truth) {
  const Eigen::RowVector2d lo = truth.colwise().minCoeff(), hi = truth.colwise().maxCoeff();
  const cv::Rect2d truth_box(lo.x(), lo.y(), hi.x() - lo.x(), hi.y() - lo.y());
  const cv::Point2d centre((lo.x() + hi.x()) / 2, (lo.y() + hi.y()) / 2);
  int best = -1;
  double best_overlap = 0.0;
  for (int k = 0; k < static_cast<int>(detections.size()); ++k) {
    const cv::Rect2d& box = detections[k].box;
    if (!box.contains(centre)) continue;
    const double inter = (box & truth_box).area();
    const double overlap = inter / (box.area() + truth_box.area() - inter);
    if (overlap > best_overlap) {
      best_overlap = overlap;
      best = k;
    }
  }
  return best_overlap > 0.2 ? best : -1;
}

FaceInitialiser train_face_initialiser(const std::vector<LabelledImage>& images, const ShapeModel& shape_model,
                                       const FaceDetectorOptions& detector_options,
                                       const std::function<void(int, int)>& progress,
                                       std::vector<std::optional<FaceDetection>>* matched) {
  if (images.empty()) throw Error("face initialiser: no training images");
  const Shape2D mean = shape_model.mean_shape();
  struct Sample {
    bool found = false;
    FaceDetection detection;
    SimilarityTransform pose;
  };
  std::vector<Sample> samples(images.size());
  std::atomic<int> done{0};
  // The placements and the start regressor learn from the upright detectors' boxes only: with the
  // rotated search's boxes among them the start regressor measured worse (dev split, fit-split
  // model: 4.25% -> 4.51% mean NME), and they are turned at run time anyway.
  // Nor from the HOG fallback's or the padded search's: the HOG boxes are mapped at run time to the
  // frontal cascade's, whose placement this learns, and the padded search runs that cascade (so a
  // model trained with them would not differ but for the faces they add).
  FaceDetector first(detector_options);  // fails here, outside the parallel region, if unloadable
#pragma omp parallel
  {
    FaceDetector detector(detector_options);
#pragma omp for schedule(dynamic)
    for (int i = 0; i < static_cast<int>(images.size()); ++i) {
      const auto detections = detector.detect_upright(images[i].image);
      const int k = match_detection(detections, images[i].shape);
      if (k >= 0) samples[i] = {true, detections[k], align_similarity(mean, images[i].shape)};
      const int finished = ++done;
#pragma omp critical
      if (progress) progress(finished, static_cast<int>(images.size()));
    }
  }

  auto learn = [&](bool frontal) {
    std::vector<double> scale, cx, cy;
    for (const auto& s : samples) {
      if (!s.found || (s.detection.view == FaceDetection::View::Frontal) != frontal) continue;
      const cv::Rect2d& box = s.detection.box;
      // The mean is centred on the origin, so the pose's translation is the face's centre.
      scale.push_back(s.pose.scale() / box.width);
      double x = (s.pose.tx - box.x) / box.width;
      if (s.detection.view == FaceDetection::View::RightProfile) x = 1.0 - x;  // learn as left
      cx.push_back(x);
      cy.push_back((s.pose.ty - box.y) / box.height);
    }
    return BoxPlacement{median(scale), median(cx), median(cy), static_cast<int>(scale.size())};
  };
  const BoxPlacement frontal = learn(true), profile = learn(false);
  if (matched) {
    matched->assign(samples.size(), std::nullopt);
    for (std::size_t i = 0; i < samples.size(); ++i)
      if (samples[i].found) (*matched)[i] = samples[i].detection;
  }
  if (frontal.samples == 0) throw Error("face initialiser: the detector found none of the training faces");
  const double rate =
      static_cast<double>(std::count_if(samples.begin(), samples.end(), [](const Sample& s) { return s.found; })) /
      static_cast<double>(samples.size());
  return FaceInitialiser(frontal, profile, rate);
}

void FaceInitialiser::write(ModelFile& file) const {
  ByteWriter out;
  for (const BoxPlacement* p : {&frontal_, &profile_}) {
    out.f64(p->scale_per_width);
    out.f64(p->centre_x);
    out.f64(p->centre_y);
    out.i32(p->samples);
  }
  out.f64(detection_rate_);
  file.add(kSectionTag, kSectionVersion, out);
}

FaceInitialiser FaceInitialiser::read(const ModelFile& file) {
  ByteReader in = file.reader(kSectionTag, kSectionVersion);
  BoxPlacement placements[2];
  for (auto& p : placements) {
    p.scale_per_width = in.f64();
    p.centre_x = in.f64();
    p.centre_y = in.f64();
    p.samples = in.i32();
    // A placement puts the model (units of order 1) in a box of any size: its scale per box
    // pixel is far from 0 and from infinity, its centre within a few box sizes of the box's.
    const bool unused = p.samples == 0 && p.scale_per_width == 0.0;
    const bool plausible = p.scale_per_width > 1e-6 && p.scale_per_width < 1e3 && std::abs(p.centre_x) < 10.0 &&
                           std::abs(p.centre_y) < 10.0;
    if (p.samples < 0 || !(unused || plausible)) in.fail("corrupt (bad box placement)");
  }
  const double rate = in.f64();
  in.expect_end();
  if (placements[0].samples == 0) in.fail("corrupt (no frontal placement)");
  if (!(rate >= 0.0 && rate <= 1.0)) in.fail("corrupt (bad detection rate)");
  return FaceInitialiser(placements[0], placements[1], rate);
}

}  // namespace facetrack
