// Avatar, Animator and the animation options (facetrack/retarget/). The Animator is ft-track
// --avatar's per-frame retargeting as a live program runs it: a SequenceRetargeter in
// CalibrationMode::Live (coefficients from the first tracked frame, the neutral face refined
// while the calibration window lasts), built from the same files ft-track reads.

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cmath>
#include <optional>
#include <string>

#include "bindings.hpp"
#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/sequence_retargeter.hpp"
#include "facetrack/track/face_model.hpp"
#include "facetrack/track/tracker.hpp"
#include "options_binding.hpp"

namespace fs = std::filesystem;

namespace facetrack::python {

namespace {

// An avatar and the path it was loaded from: the Animator finds the files that come with it
// there (beside_avatar), as ft-track --avatar does.
struct LoadedAvatar {
  Avatar avatar;
  fs::path path;

  // Blendshape coefficients from a dict (name -> value; missing names are 0) or a sequence of
  // num_blendshapes() values.
  Eigen::VectorXd coefficients(py::handle values) const {
    if (!py::isinstance<py::dict>(values)) return values.cast<Eigen::VectorXd>();
    Eigen::VectorXd b = Eigen::VectorXd::Zero(avatar.num_blendshapes());
    for (const auto& [key, value] : values.cast<py::dict>()) {
      const std::string name = py::cast<std::string>(key);
      const int j = avatar.find(name);
      if (j < 0) throw Error(avatar.source() + ": no blendshape named " + name);
      b[j] = value.cast<double>();
    }
    return b;
  }
};

// What the Animator needs of SequenceRetargetOptions: push() hands back each frame as it comes.
void check_per_frame(const SequenceRetargetOptions& options) {
  const int look_ahead = options.mode == CalibrationMode::Live ? options.live_smoothing_radius : options.smoothing.radius;
  if (look_ahead > 0)
    throw Error("Animator: the landmark smoothing's look-ahead must be 0 (live_smoothing_radius, or smoothing.radius "
                "outside CalibrationMode.Live): push() returns each frame's coefficients at once");
  if (options.neutral_frame == 0) return;  // frame 0 is the neutral face: nothing is held back
  if (options.neutral_frame > 0)
    throw Error(
        "Animator: neutral_frame must be -1 (calibrated live) or 0 (the first frame): frames before a later "
        "one would be held back, and push() returns each frame's coefficients");
  if (options.mode != CalibrationMode::Live)
    throw Error(
        "Animator: options.mode must be CalibrationMode.Live (Offline holds the calibration window back; "
        "ft-retarget retargets a whole tracking CSV that way); start from Animator.default_options()");
}

class Animator {
 public:
  Animator(const LoadedAvatar& avatar, const SequenceRetargetOptions& options, const fs::path& prior,
           const fs::path& landmark_mean, const fs::path& landmark_basis)
      : names_(avatar.avatar.names()),
        retargeter_(make_retargeter(avatar, options, prior, landmark_mean, landmark_basis)) {}

  // ft-track --avatar --live-calibration's: the library's defaults in CalibrationMode::Live.
  static SequenceRetargetOptions default_options() {
    SequenceRetargetOptions options;
    options.mode = CalibrationMode::Live;
    return options;
  }

  // The frame's coefficients (FrameResult::coefficients, one per blendshape; empty when the
  // frame has no face). Throws Error for a timestamp that is not finite or goes back.
  FrameResult push(const TrackedFrame& tracked, double timestamp) {
    if (!std::isfinite(timestamp)) throw Error("Animator.push: the timestamp must be a finite number of seconds");
    if (frames_ > 0 && timestamp < last_timestamp_)
      throw Error("Animator.push: timestamp " + std::to_string(timestamp) + " s is before the previous frame's (" +
                  std::to_string(last_timestamp_) + " s)");
    std::vector<FrameResult> ready = retargeter_.push(to_frame_result(tracked, frames_, timestamp));
    FACETRACK_CHECK(ready.size() == 1);  // check_per_frame's options hold nothing back
    ++frames_;
    last_timestamp_ = timestamp;
    last_ = std::move(ready.front());
    return last_;
  }
  // The avatar's blendshape names: immutable, so read without the lock.
  const std::vector<std::string>& names() const { return names_; }
  SequenceRetargeter& retargeter() { return retargeter_; }
  const FrameResult& last() const { return last_; }

 private:
  static SequenceRetargeter make_retargeter(const LoadedAvatar& avatar, const SequenceRetargetOptions& options,
                                            const fs::path& prior, const fs::path& landmark_mean,
                                            const fs::path& landmark_basis) {
    check_per_frame(options);
    options.validate();
    LandmarkModel3D model = LandmarkModel3D::load(
        landmark_mean.empty() ? beside_avatar(avatar.path, "ibug68_mean_neutral.txt") : landmark_mean,
        landmark_basis.empty() ? beside_avatar(avatar.path, "ibug68_identity_basis.txt") : landmark_basis);
    AnimationPrior animation_prior;
    if (options.retarget.prior_weight > 0) animation_prior = AnimationPrior::read(ModelFile::load(prior));
    return SequenceRetargeter(avatar.avatar, std::move(model), std::move(animation_prior), options);
  }

  const std::vector<std::string> names_;
  SequenceRetargeter retargeter_;
  int frames_ = 0;
  double last_timestamp_ = 0.0;
  FrameResult last_;
};

// The per-frame solve's options.
void bind_solve_options(py::module_& m) {
  OptionsClass<RegionWeights>(m, "RegionWeights",
                              "Weights of the squared landmark residuals by region, the nose and the eyes 1 "
                              "(C++ facetrack::RegionWeights).")
      .field("jaw", &RegionWeights::jaw, "The jaw, points 0-16.")
      .field("brows", &RegionWeights::brows, "The brows, 17-26.")
      .field("lips", &RegionWeights::lips, "The lips, 48-67.");
  OptionsClass<RetargetOptions>(m, "RetargetOptions",
                                "The per-frame solve of pose and coefficients (C++ facetrack::RetargetOptions; "
                                "docs/retargeting.md).")
      .field("prior_weight", &RetargetOptions::prior_weight, "w1 of eq. 21, the animation prior's weight (0: none).")
      .field("coefficient_weight", &RetargetOptions::coefficient_weight, "The ridge on the coefficients.")
      .field("sparsity_weight", &RetargetOptions::sparsity_weight, "The sparsity (L1) weight.")
      .field("antagonist_weight", &RetargetOptions::antagonist_weight, "The weight of antagonist products.")
      .field("antagonists", &RetargetOptions::antagonists, "Pairs of name prefixes of antagonistic shapes.")
      .field("reference_inter_ocular", &RetargetOptions::reference_inter_ocular,
             "The residuals are pixels of a face this many pixels between the eyes.")
      .field("reference_noise", &RetargetOptions::reference_noise,
             "The landmark noise at which the weights apply as given (reference pixels).")
      .field("adapt_to_noise", &RetargetOptions::adapt_to_noise,
             "Scale the prior terms by the landmark noise measured on the sequence.")
      .field("noise_time_constant", &RetargetOptions::noise_time_constant, "Of the noise estimate, frames.")
      .field("weights", &RetargetOptions::weights, "RegionWeights of the squared residuals.")
      .field("alternations", &RetargetOptions::alternations, "Pose/coefficient alternations per frame.")
      .field("pose_iterations", &RetargetOptions::pose_iterations, "Iteration limit of each pose step.")
      .field("joint_iterations", &RetargetOptions::joint_iterations,
             "Joint pose+coefficient Levenberg-Marquardt iterations after the alternation (0: none).")
      .field("coefficient_lower_bound", &RetargetOptions::coefficient_lower_bound, "0 for animation.")
      .field("excluded_prefixes", &RetargetOptions::excluded_prefixes,
             "Blendshapes whose names start with these are not solved (written as 0).");
}

// The options of the neutral face's calibration and of the user's key shapes.
void bind_calibration_options(py::module_& m) {
  OptionsClass<NeutralFrameOptions>(m, "NeutralFrameOptions", "Which frames may be the neutral face.")
      .field("search_seconds", &NeutralFrameOptions::search_seconds, "The calibration window of files (offline), seconds.")
      .field("max_rotation_degrees", &NeutralFrameOptions::max_rotation_degrees,
             "Calibration frames are turned at most this far (yaw or pitch).")
      .field("rotation_penalty", &NeutralFrameOptions::rotation_penalty, "Score per degree of rotation.")
      .field("fitted_candidates", &NeutralFrameOptions::fitted_candidates,
             "The candidates best scored by the mean face that are fitted with the identity model.");
  OptionsClass<NeutralCalibrationOptions>(m, "NeutralCalibrationOptions",
                                          "The calibration of the neutral face K0 on many frames.")
      .field("rounds", &NeutralCalibrationOptions::rounds, "Rounds (0: K0 stays the start).")
      .field("neutral_share", &NeutralCalibrationOptions::neutral_share,
             "The least expressive share of the frames that move K0.")
      .field("rest_levels", &NeutralCalibrationOptions::rest_levels, "Move K0 to each shape's rest level first.")
      .field("rest_quantile", &NeutralCalibrationOptions::rest_quantile, "How a rest level is read off.")
      .field("turn_trends", &NeutralCalibrationOptions::turn_trends,
             "Take out of the coefficients what follows the head's turn (K0's depth error).")
      .field("lower_bound", &NeutralCalibrationOptions::lower_bound, "The calibration fits' coefficient bound.")
      .field("prior_frames", &NeutralCalibrationOptions::prior_frames, "Weight of the previous K0, in frames.")
      .field("robust_threshold", &NeutralCalibrationOptions::robust_threshold,
             "Huber threshold, fraction of the inter-ocular distance.")
      .field("max_frames", &NeutralCalibrationOptions::max_frames,
             "At most this many candidates, evenly spread over the window.")
      .field("fit_alternations", &NeutralCalibrationOptions::fit_alternations,
             "Pose/coefficient alternations of each frame's fit in a round.")
      .field("fit_joint_iterations", &NeutralCalibrationOptions::fit_joint_iterations,
             "Joint iterations of each frame's fit in a round.");
  OptionsClass<LandmarkFitOptions>(m, "LandmarkFitOptions", "The 3D landmark model's fit of a neutral frame.")
      .field("iterations", &LandmarkFitOptions::iterations, "Pose/identity alternations.")
      .field("max_modes", &LandmarkFitOptions::max_modes, "Identity modes used (0: all).")
      .field("landmark_noise", &LandmarkFitOptions::landmark_noise, "Expected landmark error / inter-ocular.")
      .field("weights", &LandmarkFitOptions::weights, "RegionWeights of the squared residuals.");
  OptionsClass<DeformationTransferOptions>(m, "DeformationTransferOptions", "The key shapes' deformation transfer.")
      .field("anchor_weight", &DeformationTransferOptions::anchor_weight, "Weight of the anchor term.");
  py::enum_<ExpressionTransfer>(m, "ExpressionTransfer", "How the avatar's expressions reach the user's face.")
      .value("Displacement", ExpressionTransfer::Displacement, "The avatar's landmark displacements, unchanged.")
      .value("Deformation", ExpressionTransfer::Deformation, "Deformation transfer onto the user's neutral face.");
  OptionsClass<KeyShapeOptions>(m, "KeyShapeOptions", "How the avatar's blendshapes become the user's key shapes.")
      .field("expressions", &KeyShapeOptions::expressions, "ExpressionTransfer.")
      .field("deformation", &KeyShapeOptions::deformation, "DeformationTransferOptions.");
  OptionsClass<LandmarkSmoothingOptions>(m, "LandmarkSmoothingOptions",
                                         "Smoothing the landmarks over time, as far as their measured noise needs.")
      .field("radius", &LandmarkSmoothingOptions::radius, "Frames on each side at most; the look-ahead (0: none).")
      .field("target_noise", &LandmarkSmoothingOptions::target_noise,
             "The white landmark noise left, pixels of a face 100 px between the eyes.")
      .field("noise_frames", &LandmarkSmoothingOptions::noise_frames, "The noise estimate's averaging, frames.");
}

// Retargeting a whole sequence: its options, built of the ones above, and its statistics.
void bind_sequence_options(py::module_& m) {
  py::enum_<CalibrationMode>(m, "CalibrationMode", "How the neutral face is calibrated on a sequence.")
      .value("Offline", CalibrationMode::Offline, "Hold the window back, calibrate, then retarget (ft-retarget).")
      .value("Live", CalibrationMode::Live, "Coefficients from the first tracked frame; K0 refined in the window.");
  OptionsClass<SequenceRetargetOptions>(m, "SequenceRetargetOptions",
                                        "Retargeting a tracked sequence (C++ facetrack::SequenceRetargetOptions; "
                                        "ft-track's animation options). The Animator takes Animator.default_options().")
      .field("retarget", &SequenceRetargetOptions::retarget, "The per-frame solve (RetargetOptions).")
      .field("mode", &SequenceRetargetOptions::mode, "CalibrationMode (the Animator needs Live).")
      .field("neutral_frame", &SequenceRetargetOptions::neutral_frame,
             "-1: calibrated automatically; else this frame is the neutral face (the Animator takes 0).")
      .field("neutral", &SequenceRetargetOptions::neutral, "NeutralFrameOptions.")
      .field("calibration", &SequenceRetargetOptions::calibration, "NeutralCalibrationOptions.")
      .field("landmark_fit", &SequenceRetargetOptions::landmark_fit, "LandmarkFitOptions.")
      .field("neutral_from_image", &SequenceRetargetOptions::neutral_from_image,
             "K0 from the neutral frame's tracked landmarks lifted to 3D (else the model fit).")
      .field("key_shapes", &SequenceRetargetOptions::key_shapes, "KeyShapeOptions.")
      .field("choose_expression_transfer", &SequenceRetargetOptions::choose_expression_transfer,
             "Choose key_shapes.expressions for the avatar (Displacement for a face of the 3D landmark model).")
      .field("max_model_distance", &SequenceRetargetOptions::max_model_distance,
             "The avatar's largest distance from the model's faces (fraction of the inter-ocular distance) for "
             "Displacement.")
      .field("smoothing", &SequenceRetargetOptions::smoothing,
             "LandmarkSmoothingOptions (outside CalibrationMode.Live; the Animator needs radius 0 there).")
      .field("live_smoothing_radius", &SequenceRetargetOptions::live_smoothing_radius,
             "CalibrationMode.Live: the smoothing's look-ahead, frames (the Animator needs 0, the default).")
      .field("live_window_seconds", &SequenceRetargetOptions::live_window_seconds,
             "Live: the calibration window, seconds (offline: neutral.search_seconds).")
      .field("refine_seconds", &SequenceRetargetOptions::refine_seconds, "Live: refine K0 this often, seconds.")
      .field("refine_in_background", &SequenceRetargetOptions::refine_in_background,
             "Live: refine K0 on a background thread (frames never wait); False: at the frame that triggers it "
             "(reproducible).");
  py::class_<SequenceRetargetStatistics>(m, "SequenceRetargetStatistics",
                                         "Counts over the frames an Animator has seen.")
      .def_readonly("frames", &SequenceRetargetStatistics::frames, "Pushed.")
      .def_readonly("retargeted", &SequenceRetargetStatistics::retargeted, "With coefficients.")
      .def_readonly("failed_solves", &SequenceRetargetStatistics::failed_solves, "Tracked, but the solve failed.")
      .def_readonly("calibrations", &SequenceRetargetStatistics::calibrations, "K0 made or refined.")
      .def_readonly("rms_error", &SequenceRetargetStatistics::rms_error, "Mean reprojection RMS, pixels.");
}

void bind_avatar(py::module_& m) {
  py::class_<LoadedAvatar>(m, "Avatar",
                           "A blendshape avatar: a neutral mesh, one displacement per named blendshape, and the 68 "
                           "landmark vertices. Coordinates are the avatar's own (the ICT face: centimetres).")
      .def_static(
          "load",
          [](const fs::path& path, std::optional<fs::path> landmark_file) {
            py::gil_scoped_release release;
            return LoadedAvatar{load_avatar(path, landmark_file.value_or(fs::path())), path};
          },
          py::arg("path"), py::arg("landmark_file") = py::none(),
          "Loads a glTF 2.0 file (.glb/.gltf) or an OBJ folder, as ft-track --avatar; the landmark vertices from "
          "landmarks_ibug68.txt beside it unless `landmark_file` is given. Raises facetrack.Error naming the file.")
      .def_readonly("path", &LoadedAvatar::path, "Where it was loaded from.")
      .def_property_readonly(
          "names", [](const LoadedAvatar& a) { return a.avatar.names(); }, "The blendshape names, in order.")
      .def_property_readonly(
          "num_vertices", [](const LoadedAvatar& a) { return a.avatar.num_vertices(); }, "Mesh vertices.")
      .def_property_readonly(
          "num_blendshapes", [](const LoadedAvatar& a) { return a.avatar.num_blendshapes(); }, "Blendshapes.")
      .def_property_readonly(
          "neutral", [](const LoadedAvatar& a) { return a.avatar.neutral(); }, "The neutral mesh, V x 3.")
      .def_property_readonly(
          "triangles",
          [](const LoadedAvatar& a) {
            const auto& triangles = a.avatar.triangles();
            py::array_t<int> out({static_cast<py::ssize_t>(triangles.size()), py::ssize_t{3}});
            for (std::size_t t = 0; t < triangles.size(); ++t)
              for (int k = 0; k < 3; ++k) out.mutable_at(t, k) = triangles[t][k];
            return out;
          },
          "T x 3 vertex indices, counter-clockwise from outside.")
      .def_property_readonly(
          "landmark_indices", [](const LoadedAvatar& a) { return a.avatar.landmark_indices(); },
          "The 68 landmark vertices, iBUG order.")
      .def(
          "evaluate",
          [](const LoadedAvatar& a, const py::object& coefficients) {
            return a.avatar.evaluate(a.coefficients(coefficients));
          },
          py::arg("coefficients"),
          "The animated mesh (V x 3): neutral + sum_j b_j delta_j, for a dict name -> b_j as Animator.push returns "
          "(missing names are 0) or a sequence of num_blendshapes values.")
      .def(
          "landmarks",
          [](const LoadedAvatar& a, const py::object& coefficients) {
            return a.avatar.landmarks(a.coefficients(coefficients));
          },
          py::arg("coefficients"), "The same at the 68 landmark vertices (68 x 3).");
}

py::dict coefficient_dict(const std::vector<std::string>& names, const FrameResult& frame) {
  py::dict out;
  for (std::size_t j = 0; j < frame.coefficients.size(); ++j) out[py::str(names[j])] = frame.coefficients[j];
  return out;
}

void bind_animator(py::module_& m) {
  py::class_<Guarded<Animator>>(
      m, "Animator",
      "ft-track --avatar's per-frame retargeting, live: each tracked frame's blendshape coefficients as it comes, "
      "from the first tracked frame on (a provisional neutral face from that frame, refined while the calibration "
      "window lasts). The landmark model and the animation prior are the files ft-track reads.")
      .def(py::init([](const LoadedAvatar& avatar, std::optional<SequenceRetargetOptions> options,
                       std::optional<fs::path> prior, std::optional<fs::path> landmark_mean,
                       std::optional<fs::path> landmark_basis) {
             const SequenceRetargetOptions o = options.value_or(Animator::default_options());
             const fs::path prior_file =
                 prior ? *prior
                       : (o.retarget.prior_weight > 0
                              ? shipped_file("animation-prior.ftm", "FACETRACK_PRIOR", &default_animation_prior_path)
                              : fs::path());
             py::gil_scoped_release release;
             return std::make_unique<Guarded<Animator>>(avatar, o, prior_file, landmark_mean.value_or(fs::path()),
                                                        landmark_basis.value_or(fs::path()));
           }),
           py::arg("avatar"), py::arg("options") = py::none(), py::arg("prior") = py::none(),
           py::arg("landmark_mean") = py::none(), py::arg("landmark_basis") = py::none(),
           "options: SequenceRetargetOptions in CalibrationMode.Live (default: Animator.default_options()), or with "
           "neutral_frame 0 (the first frame is the neutral face). prior: the animation prior file (default: the "
           "shipped one; none when options.retarget.prior_weight is 0). landmark_mean, landmark_basis: the 3D "
           "landmark model (default: ibug68_mean_neutral.txt and ibug68_identity_basis.txt beside the avatar). Raises "
           "facetrack.Error for a missing or bad file, or options push() cannot work with.")
      .def_static("default_options", &Animator::default_options,
                  "SequenceRetargetOptions as ft-track --avatar --live-calibration uses them (the library's defaults, "
                  "mode Live, the refinement in the background).")
      .def(
          "push",
          [](Guarded<Animator>& animator, const TrackedFrame& tracked, double timestamp) {
            const FrameResult frame = animator.run([&](Animator& a) { return a.push(tracked, timestamp); });
            return coefficient_dict(animator.unguarded().names(), frame);
          },
          py::arg("tracked"), py::arg("timestamp"),
          "Retargets the next frame (a TrackedFrame from Tracker.track; `timestamp` in seconds, not decreasing: "
          "frame / fps for a video). Returns a dict blendshape name -> coefficient in [0, 1] for every blendshape "
          "(NaN where the solve failed; 0 for the shapes not solved), or an empty dict for a frame without a face. "
          "Runs without the GIL.")
      .def(
          "recalibrate", [](Guarded<Animator>& a) { a.run([](Animator& x) { x.retargeter().recalibrate(); }); },
          "Starts a new calibration window at the next tracked frame (e.g. someone else sat down).")
      .def_property_readonly(
          "pose",
          [](Guarded<Animator>& animator) {
            return animator.read([](Animator& a) -> py::object {
              const FrameResult& f = a.last();
              if (!f.success || f.coefficients.empty()) return py::none();
              return pose_columns(f);
            });
          },
          "The retargeter's head pose of the last pushed frame (Rx, Ry, Rz, scale, Tx, Ty, as ft-track --avatar's "
          "CSV), or None when it had no face.")
      .def_property_readonly(
          "blendshape_names", [](Guarded<Animator>& a) { return a.unguarded().names(); },
          "The avatar's blendshape names (the keys of push()'s dicts), in order.")
      .def_property_readonly(
          "calibration_report",
          [](Guarded<Animator>& a) { return a.read([](Animator& x) { return x.retargeter().calibration_report(); }); },
          "How the neutral face was made so far, for a log; empty before the first tracked frame.")
      .def_property_readonly(
          "statistics",
          [](Guarded<Animator>& a) { return a.read([](Animator& x) { return x.retargeter().statistics(); }); },
          "SequenceRetargetStatistics so far.");
}

}  // namespace

void bind_retarget(py::module_& m) {
  bind_solve_options(m);
  bind_calibration_options(m);
  bind_sequence_options(m);
  bind_avatar(m);
  bind_animator(m);
}

}  // namespace facetrack::python
