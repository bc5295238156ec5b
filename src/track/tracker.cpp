#include "facetrack/track/tracker.hpp"

#include <algorithm>
#include <cstdio>

#include "facetrack/core/error.hpp"

namespace facetrack {

void TrackerOptions::validate() const {
  detection_fit.validate();
  detection_fine_texture_step.validate();
  tracking_fit.validate();
  detector.validate();
  if (!(min_confidence >= 0.0 && min_confidence < 1.0)) throw Error("tracker: min_confidence must be in [0, 1)");
  if (redetect_interval < 1) throw Error("tracker: redetect_interval must be >= 1");
  if (complete_search_interval < 1) throw Error("tracker: complete_search_interval must be >= 1");
  if (complete_searches_after_loss < 0) throw Error("tracker: complete_searches_after_loss must be >= 0");
  if (!(profile_leave_degrees > 0.0 && profile_leave_degrees <= profile_enter_degrees && profile_enter_degrees < 90.0))
    throw Error("tracker: need 0 < profile_leave_degrees <= profile_enter_degrees < 90");
  if (!(own_texture_weight >= 0.0 && own_texture_weight <= 1.0))
    throw Error("tracker: own_texture_weight must be in [0, 1]");
  if (!(own_texture_update >= 0.0 && own_texture_update <= 1.0))
    throw Error("tracker: own_texture_update must be in [0, 1]");
  if (own_texture_update_interval < 1) throw Error("tracker: own_texture_update_interval must be >= 1");
  if (!(cut_correlation >= 0.0 && cut_correlation < 1.0)) throw Error("tracker: cut_correlation must be in [0, 1)");
}

const char* to_string(TrackStatus status) {
  switch (status) {
    case TrackStatus::Tracked:
      return "tracked";
    case TrackStatus::Redetected:
      return "detected";
    case TrackStatus::Lost:
      return "lost";
  }
  return "unknown";
}

FrameResult to_frame_result(const TrackedFrame& tracked, int frame, double timestamp) {
  FrameResult row;
  row.frame = frame;
  row.timestamp = timestamp;
  row.success = tracked.success();
  row.confidence = tracked.confidence;
  if (row.success) {
    row.shape = tracked.shape;
    if (tracked.head_pose) {
      row.rotation = tracked.head_pose->rotation;
      row.scale = tracked.head_pose->scale;
      row.translation = tracked.head_pose->translation;
    }
  }
  return row;
}

Tracker::Tracker(const FaceModel& model, TrackerOptions options, HeadPoseEstimator head_pose)
    : model_(&model),
      options_(std::move(options)),
      head_pose_(head_pose.empty() ? model.head_pose : std::move(head_pose)) {
  options_.validate();
  // The texture model is given when there is one; the fit options say whether it is used.
  const TextureModel* texture = model_->texture_or_null();
  const TextureRegressor* regressor = model_->texture_regressor_or_null();
  detection_fitter_ = std::make_unique<Fitter>(model_->shape, model_->still_image_patches(), texture, regressor,
                                               options_.detection_fit);
  detection_fine_step_ =
      FineTextureStep(model_->shape, model_->still_image_patches(), model_->fine_texture_regressor_or_null(),
                      options_.detection_fit, options_.detection_fine_texture_step);
  if (options_.detection_response_map_step.enabled && !model_->response_map_regressor.empty())
    detection_response_maps_ = &model_->response_map_regressor;
  detector_ = std::make_unique<FaceDetector>(options_.detector);
  if (options_.refinement.enabled && !model_->refiner.empty()) refiner_ = &model_->refiner;
  tracking_fitter_ =
      std::make_unique<Fitter>(model_->shape, model_->patches, texture, regressor, options_.tracking_fit);
  if (options_.profile_views && !model_->profiles.empty() && !head_pose_.empty()) {
    positive_yaw_fitter_ = std::make_unique<Fitter>(model_->shape, model_->profiles.positive_yaw, texture, regressor,
                                                    options_.tracking_fit);
    negative_yaw_fitter_ = std::make_unique<Fitter>(model_->shape, model_->profiles.negative_yaw, texture, regressor,
                                                    options_.tracking_fit);
    if (options_.detection_profile_refit) {
      detection_positive_yaw_fitter_ = std::make_unique<Fitter>(model_->shape, model_->profiles.positive_yaw, texture,
                                                                regressor, options_.detection_fit);
      detection_negative_yaw_fitter_ = std::make_unique<Fitter>(model_->shape, model_->profiles.negative_yaw, texture,
                                                                regressor, options_.detection_fit);
    }
  }
  uses_own_texture_ = options_.own_texture_weight > 0.0 && texture &&
                      tracking_fitter_->options().method == FitMethod::ClmAam &&
                      tracking_fitter_->texture_descent() == TextureDescent::ProjectOut;
}

// This face's eye and lip texture at `fit`, sampled as the fitter samples it (in the finest
// level's frame) and normalised as every texture is.
Eigen::VectorXf Tracker::texture_at(const cv::Mat& gray, const FitResult& fit) const {
  const ReferenceFrame& frame = model_->patches.scale(model_->patches.num_scales() - 1).frame;
  const SimilarityTransform to_frame = frame.image_to_frame(fit.params.pose);
  return model_->texture.sample(frame.warp(gray, to_frame), to_frame.apply(fit.shape));
}

// The tracking fits' template (TrackerOptions::own_texture_weight): after a detection, this
// face's texture at the detection fit; every own_texture_update_interval tracked frames after
// that, moved by own_texture_update towards the frame's. Then blended with the model's mean.
void Tracker::update_texture_template(const cv::Mat& gray, const FitResult& fit, TrackStatus status) {
  if (!uses_own_texture_) return;
  if (status == TrackStatus::Redetected) {
    own_texture_ = texture_at(gray, fit);
    frames_since_template_update_ = 0;
  } else {
    if (own_texture_.size() == 0 || options_.own_texture_update <= 0.0 ||
        ++frames_since_template_update_ < options_.own_texture_update_interval)
      return;
    frames_since_template_update_ = 0;
    const auto a = static_cast<float>(options_.own_texture_update);
    own_texture_ = (1.0f - a) * own_texture_ + a * texture_at(gray, fit);
  }
  const auto b = static_cast<float>(options_.own_texture_weight);
  Eigen::VectorXf mean = (1.0f - b) * model_->texture.mean() + b * own_texture_;
  normalise_texture(mean);
  if (!mean.allFinite() || mean.isZero()) return;  // a featureless patch (a blank frame): keep the template
  const auto with_template = [&mean](std::unique_ptr<Fitter>& fitter) {
    if (fitter) fitter = std::make_unique<Fitter>(fitter->with_texture_template(mean));
  };
  with_template(tracking_fitter_);
  with_template(positive_yaw_fitter_);
  with_template(negative_yaw_fitter_);
}

const Fitter& Tracker::tracking_fitter(FaceView view) const {
  if (view == FaceView::PositiveYaw && positive_yaw_fitter_) return *positive_yaw_fitter_;
  if (view == FaceView::NegativeYaw && negative_yaw_fitter_) return *negative_yaw_fitter_;
  return *tracking_fitter_;
}

namespace {

// The frame seen as 32 x 32 cells, each the mean of a block of 2 rows of 16 pixels at its centre
// (a full area average costs a sixth of a tracked frame at 360 x 288; blocks of few rows, which
// touch few cache lines, next to nothing), zero-mean and of unit norm, so that the dot product of
// two is their normalised correlation (a change of exposure or contrast does not move it). Empty
// when the frame has less contrast than one grey level's standard deviation (a blank frame).
Eigen::VectorXf frame_thumbnail(const cv::Mat& gray) {
  constexpr int kSide = 32, kBlockRows = 2, kBlockCols = 16;
  Eigen::VectorXf thumbnail(kSide * kSide);
  const auto block_start = [](int cell, int extent, int block) {
    const int centre = static_cast<int>((cell + 0.5) * extent / kSide);
    return std::clamp(centre - block / 2, 0, std::max(0, extent - block));
  };
  const int rows = std::min(kBlockRows, gray.rows), cols = std::min(kBlockCols, gray.cols);
  for (int r = 0; r < kSide; ++r) {
    const int y = block_start(r, gray.rows, rows);
    for (int c = 0; c < kSide; ++c) {
      const int x = block_start(c, gray.cols, cols);
      int sum = 0;
      for (int dy = 0; dy < rows; ++dy) {
        const unsigned char* row = gray.ptr<unsigned char>(y + dy) + x;
        for (int dx = 0; dx < cols; ++dx) sum += row[dx];
      }
      thumbnail(r * kSide + c) = static_cast<float>(sum) / static_cast<float>(rows * cols);
    }
  }
  thumbnail.array() -= thumbnail.mean();
  const float norm = thumbnail.norm();
  if (!(norm >= static_cast<float>(kSide))) return {};  // norm = standard deviation x 32
  return thumbnail / norm;
}

}  // namespace

// Whether this frame starts a new shot (TrackerOptions::cut_correlation); remembers its thumbnail.
bool Tracker::is_cut(const cv::Mat& gray) {
  if (options_.cut_correlation <= 0.0) return false;
  Eigen::VectorXf thumbnail = frame_thumbnail(gray);
  const bool cut = previous_thumbnail_.size() > 0 && thumbnail.size() > 0 &&
                   previous_thumbnail_.dot(thumbnail) < options_.cut_correlation;
  previous_thumbnail_ = std::move(thumbnail);
  return cut;
}

Tracker::~Tracker() = default;
Tracker::Tracker(Tracker&&) noexcept = default;

void Tracker::reset() {
  has_face_ = false;
  last_face_.reset();
  view_ = FaceView::Frontal;
  has_velocity_ = false;
  frames_since_detection_attempt_ = 0;
  lost_searches_ = 0;
  own_texture_.resize(0);
}

TrackedFrame Tracker::accept(const cv::Mat& gray, const FitResult& fit, TrackStatus status, FaceView view) {
  lost_searches_ = 0;
  TrackedFrame frame;
  frame.status = status;
  frame.view = view;
  if (view != FaceView::Frontal) ++statistics_.profile_frames;
  frame.confidence = fit.confidence;
  frame.texture_cost = fit.texture_cost;
  frame.shape = refiner_ ? refiner_->refine(gray, fit.shape) : fit.shape;
  frame.params = fit.params;
  frame.reason = status == TrackStatus::Tracked ? "followed from the previous frame" : "found by the detector";
  if (!head_pose_.empty()) frame.head_pose = head_pose_.estimate(frame.shape);
  update_texture_template(gray, fit, status);
  if (positive_yaw_fitter_)
    view_ = choose_view(frame.head_pose->rotation.y(), view_, options_.profile_enter_degrees,
                        options_.profile_leave_degrees);
  before_previous_ = previous_;
  has_velocity_ = has_face_ && status == TrackStatus::Tracked;
  previous_ = fit.params;
  has_face_ = true;
  const Eigen::Vector2d low = frame.shape.colwise().minCoeff(), high = frame.shape.colwise().maxCoeff();
  last_face_ = cv::Rect2d(low.x(), low.y(), high.x() - low.x(), high.y() - low.y());
  ++statistics_.tracked;
  return frame;
}

TrackedFrame Tracker::lose(std::string reason) {
  has_face_ = false;
  view_ = FaceView::Frontal;
  has_velocity_ = false;
  TrackedFrame frame;
  frame.reason = std::move(reason);
  return frame;
}

TrackedFrame Tracker::track(const cv::Mat& gray) {
  if (gray.empty() || gray.type() != CV_8U) throw Error("tracker: frames must be 8-bit grey");
  ++statistics_.frames;
  std::string why_lost;
  if (is_cut(gray)) {
    // A new shot: whatever face is there is looked for afresh, in the whole image, now.
    ++statistics_.cuts;
    reset();
    frames_since_detection_attempt_ = options_.redetect_interval;
    why_lost = "a new shot";
  }

  if (has_face_) {
    ShapeParameters start = previous_;
    if (options_.motion_prediction && has_velocity_) {
      // Constant velocity in the pose: this frame moves as the last one did.
      const SimilarityTransform step = previous_.pose * before_previous_.pose.inverse();
      start.pose = step * previous_.pose;
    }
    const FaceView view = view_;
    const FitResult fit = tracking_fitter(view).fit(gray, start);
    if (fit.confidence >= options_.min_confidence) return accept(gray, fit, TrackStatus::Tracked, view);
    char text[64];
    std::snprintf(text, sizeof text, "lost: confidence %.3f", fit.confidence);
    why_lost = text;
    has_face_ = false;
    view_ = FaceView::Frontal;
    frames_since_detection_attempt_ = options_.redetect_interval;  // try the detector right away
  }

  if (++frames_since_detection_attempt_ < options_.redetect_interval) return lose("lost: waiting to re-detect");
  frames_since_detection_attempt_ = 0;
  return redetect(gray, why_lost);
}

TrackedFrame Tracker::redetect(const cv::Mat& gray, const std::string& why_lost) {
  ++statistics_.detector_runs;
  if (options_.local_redetection && last_face_) {
    const auto fit = fit_near_detection(gray, detector_->detect_near(gray, *last_face_));
    if (fit && fit->fit.confidence >= options_.min_confidence) {
      ++statistics_.redetections;
      ++statistics_.local_redetections;
      return accept(gray, finish_detection_fit(gray, fit->fit), TrackStatus::Redetected, fit->view);
    }
  }
  const int after_first = lost_searches_++ - options_.complete_searches_after_loss;
  const bool complete = after_first < 0 || after_first % options_.complete_search_interval == 0;
  const FaceSearch search = complete ? FaceSearch::Complete : FaceSearch::FrontalOnly;
  statistics_.complete_searches += complete;
  const auto fit = fit_detected_face(
      *detector_, gray, [&](const FaceDetection& detection) { return detection_fit(gray, detection); },
      [](const ViewedFit& f) { return f.fit.confidence; }, search);
  if (!fit) return lose(why_lost.empty() ? "no face detected" : why_lost + ", no face detected");
  if (fit->fit.confidence < options_.min_confidence) {
    char text[80];
    std::snprintf(text, sizeof text, "detected, but the fit's confidence %.3f is too low", fit->fit.confidence);
    return lose(text);
  }
  if (statistics_.tracked > 0) ++statistics_.redetections;
  return accept(gray, finish_detection_fit(gray, fit->fit), TrackStatus::Redetected, fit->view);
}

FitResult Tracker::finish_detection_fit(const cv::Mat& gray, const FitResult& fit) const {
  FitResult finished = detection_fine_step_.apply(gray, fit);
  if (!detection_response_maps_ || finished.failed()) return finished;
  finished.shape =
      detection_response_maps_->correct(gray, finished.shape, model_->still_image_patches(), model_->shape);
  finished.params = model_->shape.project(finished.shape);
  return finished;
}

// The detection fit from the first of the boxes near a lost face (the largest; they are all
// upright). None without one.
std::optional<ViewedFit> Tracker::fit_near_detection(const cv::Mat& gray,
                                                     const std::vector<FaceDetection>& detections) const {
  if (detections.empty()) return std::nullopt;
  return detection_fit(gray, detections.front());
}

ViewedFit Tracker::detection_fit(const cv::Mat& gray, const FaceDetection& detection) const {
  FitResult frontal = detection_fitter_->fit(gray, initial_estimate(*model_, gray, detection));
  if (!detection_positive_yaw_fitter_) return ViewedFit{std::move(frontal), FaceView::Frontal};
  const double yaw = head_pose_.estimate(frontal.shape).rotation.y();
  return refit_turned_head(gray, std::move(frontal), yaw, options_.profile_enter_degrees,
                           *detection_positive_yaw_fitter_, *detection_negative_yaw_fitter_);
}

}  // namespace facetrack
