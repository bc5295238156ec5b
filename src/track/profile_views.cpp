#include "facetrack/track/profile_views.hpp"

#include <cmath>

#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"

namespace facetrack {

namespace {
constexpr double kDegrees = 57.29577951308232;
}

const char* to_string(FaceView view) {
  switch (view) {
    case FaceView::Frontal:
      return "frontal";
    case FaceView::PositiveYaw:
      return "profile+";
    case FaceView::NegativeYaw:
      return "profile-";
  }
  return "unknown";
}

const PatchExperts* ProfileViews::experts(FaceView view) const {
  if (empty()) return nullptr;
  switch (view) {
    case FaceView::PositiveYaw:
      return &positive_yaw;
    case FaceView::NegativeYaw:
      return &negative_yaw;
    case FaceView::Frontal:
      return nullptr;
  }
  return nullptr;
}

void ProfileViewOptions::validate() const {
  if (!(min_yaw_degrees > 0.0 && min_yaw_degrees < 90.0))
    throw Error("profile views: min_yaw_degrees must be in (0, 90)");
  if (min_faces < 1) throw Error("profile views: min_faces must be >= 1");
}

std::vector<LabelledImage> positive_yaw_faces(const std::vector<LabelledImage>& images,
                                              const HeadPoseEstimator& head_pose, double min_yaw_degrees,
                                              double label_x_offset) {
  if (head_pose.empty()) throw Error("profile views: a 3D face is needed to estimate the training faces' yaw");
  std::vector<LabelledImage> out;
  for (const auto& item : images) {
    if (item.image.empty()) throw Error(item.image_path.string() + ": profile views need the images loaded");
    if (item.shape.rows() != head_pose.mean_head().rows())
      throw Error(item.name + ": profile views need the 68 iBUG landmarks (the mean 3D head's)");
    const double yaw = head_pose.estimate(item.shape).rotation.y() * kDegrees;
    if (yaw > min_yaw_degrees) {
      out.push_back(item);
    } else if (yaw < -min_yaw_degrees) {
      LabelledImage mirrored = item;
      std::tie(mirrored.image, mirrored.shape) = mirror(item.image, item.shape, label_x_offset);
      mirrored.name += " (mirrored)";
      out.push_back(std::move(mirrored));
    }
  }
  return out;
}

ProfileViews train_profile_views(const std::vector<LabelledImage>& images, const ShapeModel& shape_model,
                                 const HeadPoseEstimator& head_pose, const PatchTrainingOptions& patch_options,
                                 const ProfileViewOptions& options,
                                 const std::function<void(const std::string&, int, int)>& progress) {
  options.validate();
  const std::vector<LabelledImage> positive = positive_yaw_faces(images, head_pose, options.min_yaw_degrees, patch_options.mirroring.label_x_offset);
  ProfileViews views;
  views.training_faces = static_cast<int>(positive.size());
  if (views.training_faces < options.min_faces) return views;
  std::vector<LabelledImage> negative;
  negative.reserve(positive.size());
  for (const auto& item : positive) {
    LabelledImage mirrored = item;
    std::tie(mirrored.image, mirrored.shape) = mirror(item.image, item.shape, patch_options.mirroring.label_x_offset);
    negative.push_back(std::move(mirrored));
  }
  PatchTrainingOptions view_options = patch_options;
  view_options.mirroring.enabled = false;
  auto tagged = [&](const char* view) {
    return [&progress, view](const std::string& stage, int done, int total) {
      if (progress) progress(std::string(view) + " " + stage, done, total);
    };
  };
  views.positive_yaw = train_patch_experts(positive, shape_model, view_options, tagged("profile view yaw+:"));
  views.negative_yaw = train_patch_experts(negative, shape_model, view_options, tagged("profile view yaw-:"));
  return views;
}

FaceView choose_view(double yaw, FaceView current, double enter_degrees, double leave_degrees) {
  const double degrees = yaw * kDegrees;
  switch (current) {
    case FaceView::PositiveYaw:
      if (degrees > leave_degrees) return current;
      break;
    case FaceView::NegativeYaw:
      if (degrees < -leave_degrees) return current;
      break;
    case FaceView::Frontal:
      break;
  }
  if (degrees > enter_degrees) return FaceView::PositiveYaw;
  if (degrees < -enter_degrees) return FaceView::NegativeYaw;
  return FaceView::Frontal;
}

ViewedFit refit_turned_head(const cv::Mat& gray, FitResult frontal, double yaw, double min_yaw_degrees,
                            const Fitter& positive_yaw, const Fitter& negative_yaw) {
  ViewedFit result{std::move(frontal), choose_view(yaw, FaceView::Frontal, min_yaw_degrees, min_yaw_degrees)};
  if (result.view == FaceView::Frontal) return result;
  const Fitter& profile = result.view == FaceView::PositiveYaw ? positive_yaw : negative_yaw;
  FitResult refit = profile.fit(gray, result.fit.params);
  if (refit.confidence >= result.fit.confidence) return ViewedFit{std::move(refit), result.view};
  result.view = FaceView::Frontal;
  return result;
}

}  // namespace facetrack
