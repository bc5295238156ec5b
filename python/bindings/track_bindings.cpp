// FaceModel, ImageAligner and Tracker with their options and results (facetrack/track/).
// ImageAligner() and Tracker() with no options are ft-track --images and ft-track --video:
// those tools pass the library's defaults, and the head pose of the model's mean head.

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <optional>

#include "bindings.hpp"
#include "facetrack/core/geometry3d.hpp"
#include "facetrack/track/face_model.hpp"
#include "facetrack/track/head_pose.hpp"
#include "facetrack/track/image_aligner.hpp"
#include "facetrack/track/tracker.hpp"
#include "image_input.hpp"
#include "options_binding.hpp"

namespace fs = std::filesystem;

namespace facetrack::python {

namespace {

// A fit's landmarks as a new (68, 2) float64 array, or None for no face.
py::object landmarks_or_none(bool found, const Shape2D& shape) {
  if (!found || shape.rows() == 0) return py::none();
  return py::cast(Shape2D(shape));
}

void bind_track_options(py::module_& m) {
  OptionsClass<FaceDetectorOptions>(m, "FaceDetectorOptions",
                                    "The face detector (OpenCV's Viola-Jones cascades from Debian's opencv-data, and "
                                    "dlib's HOG detector as their fallback; C++ facetrack::FaceDetectorOptions).")
      .field("frontal_cascade", &FaceDetectorOptions::frontal_cascade, "The frontal cascade file.")
      .field("profile_cascade", &FaceDetectorOptions::profile_cascade,
             "The profile cascade file (empty: no profile pass).")
      .field("scale_factor", &FaceDetectorOptions::scale_factor, "The cascade's scale step.")
      .field("min_neighbours", &FaceDetectorOptions::min_neighbours, "The cascade's minimum support for a box.")
      .field("min_face_fraction", &FaceDetectorOptions::min_face_fraction,
             "The smallest face searched for, as a fraction of the image's shorter side.")
      .field("max_image_side", &FaceDetectorOptions::max_image_side,
             "Images are shrunk to this longer side for the detection (speed).")
      .field("rotated_search_degrees", &FaceDetectorOptions::rotated_search_degrees,
             "Where the cascades find nothing, search the image turned this far either way (0: off).")
      .field("rotated_min_confidence", &FaceDetectorOptions::rotated_min_confidence,
             "A still-image fit from a box of the rotated search counts only from this confidence.")
      .field("upright_min_confidence", &FaceDetectorOptions::upright_min_confidence,
             "A fit from an upright box below this confidence is doubted: the other boxes and the fallback searches "
             "are fitted too and the first sure fit taken, else the most confident (0: take the upright box as it "
             "is).")
      .field("hog_fallback", &FaceDetectorOptions::hog_fallback,
             "Where the upright cascades find nothing, also run dlib's HOG frontal face detector.")
      .field("hog_upsample_max_side", &FaceDetectorOptions::hog_upsample_max_side,
             "The HOG detector searches images with at most this longer side (after the shrink) enlarged twice "
             "over (0: never).")
      .field("padded_search_border", &FaceDetectorOptions::padded_search_border,
             "After the HOG fallback, the frontal cascade and dlib's detector search the image with its edges "
             "repeated for this fraction of its longer side, for faces that fill the picture (0: never).")
      .field("padded_search_min_face", &FaceDetectorOptions::padded_search_min_face,
             "The padded search's smallest face, as a fraction of the image's shorter side.");
  OptionsClass<ProfileRefitOptions>(m, "ProfileRefitOptions",
                                    "The still-image second pass for a turned head with the profile view's patch "
                                    "experts (C++ facetrack::ProfileRefitOptions).")
      .field("enabled", &ProfileRefitOptions::enabled, "Fit a turned head again with its profile view.")
      .field("head_pose", &ProfileRefitOptions::head_pose,
             "The mean 3D head that gives the yaw (an empty HeadPoseEstimator: the model's own).")
      .field("min_yaw_degrees", &ProfileRefitOptions::min_yaw_degrees, "Refit beyond this yaw, in (0, 90).");
  OptionsClass<MirroredFitOptions>(m, "MirroredFitOptions",
                                   "Each photo fitted again flipped left to right, and the two fits averaged (C++ "
                                   "facetrack::MirroredFitOptions).")
      .field("enabled", &MirroredFitOptions::enabled, "Fit the mirrored photo too.")
      .field("max_disagreement", &MirroredFitOptions::max_disagreement,
             "Average only where the fits' mean point distance is under this fraction of the inter-ocular distance.");
  OptionsClass<FineTextureStepOptions>(m, "FineTextureStepOptions",
                                       "A last level of each fit from a detection with the model's fine texture "
                                       "regressor (C++ facetrack::FineTextureStepOptions).")
      .field("enabled", &FineTextureStepOptions::enabled, "Take the step (when the model has the regressor).")
      .field("window", &FineTextureStepOptions::window, "The level's search window (odd, pixels of the finest scale).")
      .field("texture_weight", &FineTextureStepOptions::texture_weight, "w of eq. 8 for the level, in (0, 1].");
  OptionsClass<ResponseMapStepOptions>(m, "ResponseMapStepOptions",
                                       "The last correction of a fit from a detection by the model's response maps' "
                                       "regressor (C++ facetrack::ResponseMapStepOptions).")
      .field("enabled", &ResponseMapStepOptions::enabled, "Correct the fit (when the model has the regressor).");
  OptionsClass<TrackerOptions>(
      m, "TrackerOptions", "The video tracker (C++ facetrack::TrackerOptions). The defaults are ft-track --video's.")
      .field("detection_fit", &TrackerOptions::detection_fit, "The fit after a detection (FitOptions).")
      .field("detection_fine_texture_step", &TrackerOptions::detection_fine_texture_step,
             "The fine texture step after it (FineTextureStepOptions).")
      .field("detection_response_map_step", &TrackerOptions::detection_response_map_step,
             "Then the response maps' regressor (ResponseMapStepOptions).")
      .field("tracking_fit", &TrackerOptions::tracking_fit, "The fit from the previous frame (FitOptions).")
      .field("detector", &TrackerOptions::detector, "The face detector (FaceDetectorOptions).")
      .field("min_confidence", &TrackerOptions::min_confidence, "A fit below this confidence is a lost face.")
      .field("cut_correlation", &TrackerOptions::cut_correlation,
             "A frame whose thumbnail correlates with the previous one's by less than this is a hard cut (0: none).")
      .field("redetect_interval", &TrackerOptions::redetect_interval, "While lost, detect every this many frames.")
      .field("complete_search_interval", &TrackerOptions::complete_search_interval,
             "While lost, after the first complete_searches_after_loss searches, the whole-image search is complete "
             "every this many searches and the frontal cascade's alone in between (1: complete every time).")
      .field("complete_searches_after_loss", &TrackerOptions::complete_searches_after_loss,
             "While lost, the first this many whole-image searches are all complete.")
      .field("local_redetection", &TrackerOptions::local_redetection,
             "Search a lost face near where it was last seen first, then the whole image.")
      .field("motion_prediction", &TrackerOptions::motion_prediction,
             "Start each frame from the previous fit moved by the last frame's motion.")
      .field("profile_views", &TrackerOptions::profile_views, "Use the profile views for a turned head.")
      .field("own_texture_weight", &TrackerOptions::own_texture_weight,
             "The frame-to-frame fits' texture template this far, in [0, 1], from the model's mean towards the "
             "face's own texture.")
      .field("own_texture_update", &TrackerOptions::own_texture_update,
             "Every own_texture_update_interval tracked frames, the own texture moved this far towards the frame's.")
      .field("own_texture_update_interval", &TrackerOptions::own_texture_update_interval,
             "Tracked frames between the own texture's updates.")
      .field("detection_profile_refit", &TrackerOptions::detection_profile_refit,
             "Fit a detection whose head is turned beyond profile_enter_degrees again with that side's profile "
             "experts.")
      .field("profile_enter_degrees", &TrackerOptions::profile_enter_degrees,
             "Use a profile view beyond this yaw (degrees).")
      .field("profile_leave_degrees", &TrackerOptions::profile_leave_degrees,
             "Go back to the frontal view below this yaw (at most profile_enter_degrees).");
}

void bind_geometry(py::module_& m) {
  py::class_<WeakPerspectivePose>(
      m, "WeakPerspectivePose",
      "A weak-perspective head pose: image = scale * (R * F * p)_xy + translation for a "
      "3D point p in avatar axes, R = Rx(rx) Ry(ry) Rz(rz) (facetrack/core/geometry3d.hpp).")
      .def(py::init<>(), "The identity pose (scale 1).")
      .def_readwrite("rotation", &WeakPerspectivePose::rotation, "(rx, ry, rz): pitch, yaw, roll in radians.")
      .def_readwrite("scale", &WeakPerspectivePose::scale, "Pixels per model unit.")
      .def_readwrite("translation", &WeakPerspectivePose::translation, "(tx, ty) in pixels.")
      .def("project", &WeakPerspectivePose::project, py::arg("points"),
           "Where N x 3 points land in the image: an N x 2 array of pixels.")
      .def_property_readonly("row", &pose_columns<WeakPerspectivePose>,
                             "Rx, Ry, Rz, scale, Tx, Ty: the pose columns of ft-track's CSV.")
      .def("__repr__", [](const WeakPerspectivePose& p) {
        return py::str("WeakPerspectivePose(rotation={}, scale={}, translation={})")
            .format(py::cast(p.rotation), p.scale, py::cast(p.translation));
      });
  py::class_<HeadPoseEstimator>(m, "HeadPoseEstimator",
                                "Head pose from 68 image landmarks: a rigid mean 3D head fitted under weak perspective "
                                "in closed form. Empty: none (the Tracker then uses the model's).")
      .def(py::init<>(), "An empty estimator.")
      .def(py::init<Points3D>(), py::arg("mean_head"), "From the 68 x 3 points of a mean 3D head (avatar axes).")
      .def_static("load_landmarks_3d", &HeadPoseEstimator::load_landmarks_3d, py::arg("path"),
                  "The mean head of a 3D landmark file (e.g. an ICT avatar's ibug68_mean_neutral.txt), as ft-track "
                  "--landmarks-3d reads it.")
      .def_property_readonly("empty", &HeadPoseEstimator::empty, "Whether there is no mean head.")
      .def_property_readonly("mean_head", &HeadPoseEstimator::mean_head, "The 68 x 3 mean head.")
      .def("estimate", &HeadPoseEstimator::estimate, py::arg("landmarks"),
           "The WeakPerspectivePose of a (68, 2) image shape (must not be empty).")
      .def("project", &HeadPoseEstimator::project, py::arg("pose"), "The mean head's 68 points under `pose`.");
}

void bind_face_model(py::module_& m) {
  py::class_<FaceModel>(
      m, "FaceModel",
      "Everything ft-train learns, from one .ftm file: the shape and texture models, the patch "
      "experts and profile views, the detector-box initialiser and start regressor, the mean 3D head.")
      .def_static(
          "load",
          [](std::optional<fs::path> path) {
            const fs::path file = path ? *path : shipped_file("face68.ftm", "FACETRACK_MODEL", &default_model_path);
            py::gil_scoped_release release;
            return FaceModel::load(file);
          },
          py::arg("path") = py::none(),
          "Loads a model file; without a path, the shipped model (default_path()). Raises facetrack.Error naming the "
          "file and what is wrong with it.")
      .def_static(
          "default_path", [] { return shipped_file("face68.ftm", "FACETRACK_MODEL", &default_model_path); },
          "The shipped model: $FACETRACK_MODEL if set, else share/facetrack/models/face68.ftm of the prefix this "
          "package was installed to, else the one of the running program's prefix, else models/face68.ftm of the "
          "source tree. Raises facetrack.Error listing the places looked at when none exists.")
      .def_property_readonly(
          "num_landmarks", [](const FaceModel& model) { return model.shape.num_points(); }, "Landmarks (68).")
      .def_property_readonly(
          "num_shape_modes", [](const FaceModel& model) { return model.shape.num_modes(); }, "Shape modes.")
      .def_property_readonly(
          "has_texture", [](const FaceModel& model) { return !model.texture.empty(); },
          "Whether the model has the texture model (needed by FitMethod.ClmAam with the project-out step).")
      .def_property_readonly(
          "has_profile_views", [](const FaceModel& model) { return !model.profiles.empty(); },
          "Whether the model has patch experts for turned heads.")
      .def_property_readonly(
          "has_still_image_patches", [](const FaceModel& model) { return !model.still_patches.empty(); },
          "Whether the model has patch experts of its own for still images and the tracker's detection fits "
          "(more feature channels; else the tracker's serve there too).")
      .def_property_readonly(
          "has_fine_texture_regressor", [](const FaceModel& model) { return !model.fine_texture_regressor.empty(); },
          "Whether the model has the fine texture regressor, whose step ends the fits from a detection "
          "(FineTextureStepOptions).")
      .def_property_readonly(
          "has_response_map_regressor", [](const FaceModel& model) { return !model.response_map_regressor.empty(); },
          "Whether the model has the response maps' regressor, which corrects the fits from a detection last "
          "(ResponseMapStepOptions).")
      .def_property_readonly(
          "head_pose", [](const FaceModel& model) { return model.head_pose; },
          "The model's mean 3D head (HeadPoseEstimator; empty in models trained before it).");
}

void bind_image_aligner(py::module_& m) {
  py::enum_<FaceView>(m, "FaceView", "The patch experts a fit used.")
      .value("Frontal", FaceView::Frontal)
      .value("PositiveYaw", FaceView::PositiveYaw, "A head turned to positive yaw (the subject's right).")
      .value("NegativeYaw", FaceView::NegativeYaw, "A head turned to negative yaw.");
  py::enum_<FaceDetection::Source>(m, "DetectionSource", "Which detector found a face.")
      .value("Cascade", FaceDetection::Source::Cascade, "One of OpenCV's cascades.")
      .value("Hog", FaceDetection::Source::Hog, "dlib's HOG detector, the cascades' fallback.")
      .value("Padded", FaceDetection::Source::Padded,
             "The padded search: the frontal cascade or dlib's detector over the image with its edges repeated (a "
             "face that fills the picture).");
  py::class_<FaceDetection>(m, "FaceDetection", "A detected face's box.")
      .def_property_readonly(
          "box", [](const FaceDetection& d) { return py::make_tuple(d.box.x, d.box.y, d.box.width, d.box.height); },
          "(x, y, width, height) in pixels; turned by `rotation` about its centre.")
      .def_readonly("rotation", &FaceDetection::rotation, "Radians; non-zero from the rotated search.")
      .def_readonly("neighbours", &FaceDetection::neighbours, "The cascade's support for the box.")
      .def_readonly("source", &FaceDetection::source, "Which detector found it (DetectionSource).");
  py::class_<ImageAlignment>(m, "ImageAlignment", "The landmarks of the largest face of an image (ImageAligner.align).")
      .def_readonly("found", &ImageAlignment::found, "Whether a face was found (and fitted).")
      .def_property_readonly(
          "confidence", [](const ImageAlignment& a) { return a.found ? a.fit.confidence : 0.0; },
          "The fit's mean calibrated patch probability in [0, 1] (ft-track's confidence column); 0 without a face.")
      .def_property_readonly(
          "landmarks", [](const ImageAlignment& a) { return landmarks_or_none(a.found, a.fit.shape); },
          "The 68 iBUG landmarks, a (68, 2) float64 array of 0-based pixel coordinates (x, y); None without a face.")
      .def_property_readonly(
          "detection", [](const ImageAlignment& a) { return a.found ? py::cast(a.detection) : py::none(); },
          "The detector's box the fit started from (FaceDetection), or None.")
      .def_property_readonly(
          "fit_status", [](const ImageAlignment& a) { return a.found ? py::cast(a.fit.status) : py::none(); },
          "Why the fit stopped (FitStatus), or None.")
      .def_property_readonly(
          "reason", [](const ImageAlignment& a) { return a.found ? a.fit.reason : std::string("no face detected"); },
          "Why the fit stopped, in a sentence; or why there is no face.")
      .def_readonly("view", &ImageAlignment::view, "The patch experts of the final fit (FaceView).")
      .def_readonly("boxes_fitted", &ImageAlignment::boxes_fitted,
                    "How many detector boxes were fitted to choose this one (more than 1 when the first was doubted).")
      .def_readonly("mirrored_fit_averaged", &ImageAlignment::mirrored_fit_averaged,
                    "Whether the landmarks are the mean of the photo's fit and the mirrored photo's.");

  py::class_<Guarded<ImageAligner>>(m, "ImageAligner",
                                    "Landmarks in still images: detect the largest face, fit, and fit a turned head "
                                    "again with its profile view. One instance may serve many images; its calls "
                                    "run one at a time.")
      .def(py::init([](const FaceModel& model, std::optional<FitOptions> fit,
                       std::optional<FaceDetectorOptions> detector, std::optional<ProfileRefitOptions> profile_refit,
                       std::optional<MirroredFitOptions> mirrored_fit,
                       std::optional<FineTextureStepOptions> fine_texture_step,
                       std::optional<ResponseMapStepOptions> response_map_step) {
             return std::make_unique<Guarded<ImageAligner>>(
                 model, fit.value_or(FitOptions{}), detector.value_or(FaceDetectorOptions{}),
                 profile_refit.value_or(ProfileRefitOptions{}), RefinementOptions{},
                 mirrored_fit.value_or(MirroredFitOptions{}), fine_texture_step.value_or(FineTextureStepOptions{}),
                 response_map_step.value_or(ResponseMapStepOptions{}));
           }),
           py::arg("model"), py::arg("fit_options") = py::none(), py::arg("detector_options") = py::none(),
           py::arg("profile_refit") = py::none(), py::arg("mirrored_fit") = py::none(),
           py::arg("fine_texture_step") = py::none(), py::arg("response_map_step") = py::none(),
           py::keep_alive<1, 2>(),
           "With no options: ft-track --images' defaults. Raises facetrack.Error for invalid options or a cascade "
           "that cannot be loaded.")
      .def(
          "align",
          [](Guarded<ImageAligner>& aligner, const py::object& image) {
            const ImageView view = view_image(image);
            return aligner.run([&](ImageAligner& a) { return a.align(gray_image(view)); });
          },
          py::arg("image"),
          "The landmarks of the largest face of `image`: a numpy array, HxW uint8 (grey) or HxWx3 uint8 (BGR, as "
          "cv2.imread gives it), read in place; converted to grey as ft-track does (facetrack.to_gray). Runs without "
          "the GIL. Returns an ImageAlignment (found is False when there is no face).");
}

void bind_tracker(py::module_& m) {
  py::enum_<TrackStatus>(m, "TrackStatus", "How a video frame's face was found.")
      .value("Tracked", TrackStatus::Tracked, "Followed from the previous frame.")
      .value("Redetected", TrackStatus::Redetected, "Found by the detector in this frame (first frame, after a loss).")
      .value("Lost", TrackStatus::Lost, "No face this frame.");
  py::class_<TrackedFrame>(m, "TrackedFrame", "One video frame's face (Tracker.track).")
      .def_property_readonly("success", &TrackedFrame::success, "Whether the frame has a face (not Lost).")
      .def_readonly("status", &TrackedFrame::status, "TrackStatus.")
      .def_readonly("reason", &TrackedFrame::reason, "Why, in a few words ('low confidence 0.01', ...).")
      .def_readonly("confidence", &TrackedFrame::confidence, "The fit's confidence (ft-track's confidence column).")
      .def_readonly("texture_cost", &TrackedFrame::texture_cost,
                    "The fit's texture residual Q_aam at its last texture step (0 without the texture term).")
      .def_property_readonly(
          "landmarks", [](const TrackedFrame& t) { return landmarks_or_none(t.success(), t.shape); },
          "A (68, 2) float64 array of 0-based pixels, as ft-track's x_i, y_i columns; None when lost.")
      .def_property_readonly(
          "pose",
          [](const TrackedFrame& t) {
            return t.success() && t.head_pose ? py::object(pose_columns(*t.head_pose)) : py::none();
          },
          "The head pose as ft-track's CSV writes it: a float64 array Rx, Ry, Rz (radians), scale, Tx, Ty (pixels); "
          "None when lost or without a mean 3D head.")
      .def_property_readonly(
          "head_pose",
          [](const TrackedFrame& t) { return t.success() && t.head_pose ? py::cast(*t.head_pose) : py::none(); },
          "The head pose as a WeakPerspectivePose, or None.")
      .def_readonly("view", &TrackedFrame::view, "The patch experts this frame was fitted with (FaceView).");
  py::class_<TrackerStatistics>(m, "TrackerStatistics", "Counts over the frames a Tracker has seen.")
      .def_readonly("frames", &TrackerStatistics::frames, "Frames tracked so far (with a face or not).")
      .def_readonly("tracked", &TrackerStatistics::tracked, "Frames with a face.")
      .def_readonly("redetections", &TrackerStatistics::redetections, "Detector successes after the first.")
      .def_readonly("local_redetections", &TrackerStatistics::local_redetections,
                    "Re-detections found near the lost face (TrackerOptions.local_redetection).")
      .def_readonly("profile_frames", &TrackerStatistics::profile_frames, "Frames fitted with a profile view.")
      .def_readonly("detector_runs", &TrackerStatistics::detector_runs, "Frames on which the face detector ran.")
      .def_readonly("complete_searches", &TrackerStatistics::complete_searches,
                    "Whole-image searches that ran every search (the others, the frontal cascade's alone).")
      .def_readonly("cuts", &TrackerStatistics::cuts, "Frames taken as a hard cut (TrackerOptions.cut_correlation).");

  py::class_<Guarded<Tracker>>(m, "Tracker",
                               "The per-video tracker: detect, fit, then follow the face from frame to frame and "
                               "re-detect when it is lost. Frames must be consecutive frames of one video.")
      .def(py::init([](const FaceModel& model, std::optional<TrackerOptions> options,
                       std::optional<HeadPoseEstimator> head_pose) {
             return std::make_unique<Guarded<Tracker>>(model, options.value_or(TrackerOptions{}),
                                                       head_pose.value_or(HeadPoseEstimator{}));
           }),
           py::arg("model"), py::arg("options") = py::none(), py::arg("head_pose") = py::none(), py::keep_alive<1, 2>(),
           "With no options: ft-track --video's defaults, and the head pose of the model's mean head (or of "
           "`head_pose`, e.g. HeadPoseEstimator.load_landmarks_3d(path), as --landmarks-3d). Raises facetrack.Error "
           "for invalid options.")
      .def(
          "track",
          [](Guarded<Tracker>& tracker, const py::object& frame) {
            const ImageView view = view_image(frame);
            return tracker.run([&](Tracker& t) { return t.track(gray_image(view)); });
          },
          py::arg("frame"),
          "Tracks the next frame (a numpy array as for ImageAligner.align, read in place; as cv2.VideoCapture.read "
          "gives it). Runs without the GIL. Returns a TrackedFrame; a lost face is a status, not an error.")
      .def(
          "reset", [](Guarded<Tracker>& tracker) { tracker.run([](Tracker& t) { t.reset(); }); },
          "Forgets the face: the next frame starts with a detection (a new video).")
      .def_property_readonly(
          "statistics",
          [](Guarded<Tracker>& tracker) { return tracker.read([](Tracker& t) { return t.statistics(); }); },
          "TrackerStatistics so far.")
      .def_property_readonly(
          "options", [](Guarded<Tracker>& tracker) { return tracker.read([](Tracker& t) { return t.options(); }); },
          "A copy of the TrackerOptions in use.");
}

}  // namespace

void bind_track(py::module_& m) {
  bind_track_options(m);
  bind_geometry(m);
  bind_face_model(m);
  bind_image_aligner(m);
  bind_tracker(m);
}

}  // namespace facetrack::python
