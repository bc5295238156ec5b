#pragma once
// Profile views (the paper's "two models for left and right profile images"): patch experts
// trained only on faces turned far to one side, used instead of the frontal experts while the
// head is turned that way. The shape model is shared (it already spans turned faces); what
// changes with the view is the local appearance around each landmark (a jaw point on the
// silhouette against the background, a nose wing hidden behind the nose).
//
// The views are named by the sign of the head-pose yaw (HeadPoseEstimator; the axes of
// facetrack/core/geometry3d.hpp): `positive_yaw` experts are trained on faces with yaw > +min_yaw and on the
// mirror images of faces with yaw < -min_yaw (a mirror flips the yaw's sign); `negative_yaw` on
// the mirror images of all of those.

#include <functional>
#include <string>
#include <vector>

#include "facetrack/core/dataset.hpp"
#include "facetrack/fit/fitter.hpp"
#include "facetrack/models/shape_model.hpp"
#include "facetrack/patches/patch_expert_training.hpp"
#include "facetrack/patches/patch_experts.hpp"
#include "facetrack/track/head_pose.hpp"

namespace facetrack {

enum class FaceView { Frontal, PositiveYaw, NegativeYaw };
const char* to_string(FaceView view);

struct ProfileViews {
  // The model file sections of the two views (laid out as PatchExperts::kSectionTag).
  static constexpr SectionTag kPositiveYawTag = make_tag("PTVP");
  static constexpr SectionTag kNegativeYawTag = make_tag("PTVN");

  PatchExperts positive_yaw;
  PatchExperts negative_yaw;
  // Faces per view that train_profile_views found (set by training, also when too few to train;
  // not stored in the model file).
  int training_faces = 0;
  bool empty() const { return positive_yaw.empty() || negative_yaw.empty(); }
  // The experts of `view` (the frontal ones are not held here: nullptr).
  const PatchExperts* experts(FaceView view) const;
};

struct ProfileViewOptions {
  // A training face belongs to a profile view when its yaw (from its labelled landmarks) is
  // beyond this, either way.
  double min_yaw_degrees = 25.0;
  // Fewer profile faces than this (after mirroring them to one side): no views are trained.
  int min_faces = 60;

  void validate() const;  // throws Error
};

// The training faces of the positive-yaw view: faces with yaw > min_yaw as they are, and the
// mirror images of faces with yaw < -min_yaw (mirror(), with the labels' x offset of Mirroring).
// Images must be loaded, shapes of the mean head's 68 points; throws Error otherwise or when
// `head_pose` is empty.
std::vector<LabelledImage> positive_yaw_faces(const std::vector<LabelledImage>& images,
                                              const HeadPoseEstimator& head_pose, double min_yaw_degrees,
                                              double label_x_offset = 0.0);

// Trains both views (patch_options.mirroring.enabled is ignored: the views are made by mirroring
// on purpose; its label_x_offset is used). Returns empty views (with training_faces set) when there are fewer than
// options.min_faces profile faces.
ProfileViews train_profile_views(const std::vector<LabelledImage>& images, const ShapeModel& shape_model,
                                 const HeadPoseEstimator& head_pose, const PatchTrainingOptions& patch_options,
                                 const ProfileViewOptions& options = {},
                                 const std::function<void(const std::string&, int, int)>& progress = {});

// The view for a head turned by `yaw` (radians), with hysteresis: a profile view is entered
// beyond enter_degrees and left below leave_degrees, so that a head held near the threshold does
// not switch experts every frame.
FaceView choose_view(double yaw, FaceView current, double enter_degrees, double leave_degrees);

// A fit and the patch experts it ended with.
struct ViewedFit {
  FitResult fit;
  FaceView view = FaceView::Frontal;
};

// The second pass of a fit from a detection box (a still image's, ImageAligner; the tracker's
// after a detection): a frontal fit whose head is turned beyond `min_yaw_degrees` (`yaw`, radians,
// its head pose) fitted again from where it ended with that side's profile experts. The refit is
// kept when its confidence (FitResult::confidence) is at least the frontal fit's, else the frontal
// fit stays: always taken, it lost frames on a moving-photo clip of an unseen face turned just
// beyond the threshold while mending one turned further; kept by its confidence, it mended that one
// and lost none, and the dev split's photos gained 0.004 per photo (docs/results.md, "The profile
// refit after a detection").
ViewedFit refit_turned_head(const cv::Mat& gray, FitResult frontal, double yaw, double min_yaw_degrees,
                            const Fitter& positive_yaw, const Fitter& negative_yaw);

}  // namespace facetrack
