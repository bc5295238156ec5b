// The fit's enums and FitOptions (facetrack/fit/fitter.hpp).

#include "bindings.hpp"
#include "facetrack/fit/fitter.hpp"
#include "options_binding.hpp"

namespace facetrack::python {

namespace {

// An enum of the library; one with words (enum_words.hpp) also converts from its words
// (FitMethod("clm+aam")) and has them as .word.
template <typename Enum>
py::enum_<Enum> bind_enum(py::module_& m, const char* name, const char* doc) {
  py::enum_<Enum> e(m, name, doc);
  if constexpr (HasEnumWords<Enum>::value) {
    e.def(py::init([](const std::string& word) { return parse_enum<Enum>(word); }), py::arg("word"),
          "The value of one of the enum's words, as ft-track's options spell it.");
    e.def_property_readonly(
        "word", [](Enum value) { return enum_word(value); }, "The value's word, as ft-track's options spell it.");
  }
  return e;
}

}  // namespace

void bind_fit_options(py::module_& m) {
  bind_enum<FitMethod>(m, "FitMethod", "The fit's objective (word: 'clm' or 'clm+aam').")
      .value("Clm", FitMethod::Clm, "The patch experts and the shape prior only (the paper's eq. 6).")
      .value("ClmAam", FitMethod::ClmAam, "Plus the AAM texture term of the eyes and lips (eq. 8).");
  bind_enum<TextureDescent>(m, "TextureDescent",
                            "How the texture term makes its step ('auto', 'learned', "
                            "'project-out').")
      .value("Auto", TextureDescent::Auto, "Learned when the model has a texture regressor, else ProjectOut.")
      .value("ProjectOut", TextureDescent::ProjectOut, "The paper's project-out linearisation (eqs. 13-16).")
      .value("Learned", TextureDescent::Learned, "The model's texture regressor's landmark targets.");
  bind_enum<ResponseApproximation>(m, "ResponseApproximation",
                                   "How a patch expert's response map is approximated ('gaussian' or 'kde').")
      .value("Gaussian", ResponseApproximation::Gaussian, "The paper's eq. 5: a Gaussian at the peak.")
      .value("KdeMeanShift", ResponseApproximation::KdeMeanShift, "Regularised landmark mean-shift (kernel density).");
  bind_enum<TextureScaling>(m, "TextureScaling",
                            "How K of eq. 8 makes the texture term commensurate with the CLM's ('trace' or 'cost').")
      .value("HessianTrace", TextureScaling::HessianTrace, "K = trace(H_c) / trace(H_a).")
      .value("CostRatio", TextureScaling::CostRatio, "K = Q_clm / Q_aam.");
  bind_enum<FitStatus>(m, "FitStatus", "Why a fit stopped.")
      .value("Converged", FitStatus::Converged, "The finest level stopped because the shape no longer moved.")
      .value("MaxIterations", FitStatus::MaxIterations, "Every iteration of the finest level was used.")
      .value("NonFiniteStep", FitStatus::NonFiniteStep, "The last system had no finite solution; the estimate before.")
      .value("BadStart", FitStatus::BadStart, "No fit: the start pose was not usable.")
      .value("Diverged", FitStatus::Diverged, "No fit: the estimate ran off.");

  OptionsClass<FitOptions>(m, "FitOptions",
                           "The fit of one face (C++ facetrack::FitOptions). The defaults are ft-track's still-image "
                           "fit; TrackerOptions holds the video fits. Window sizes, covariances and tolerances are in "
                           "reference-frame pixels, whatever the face's size.")
      .field("windows", &FitOptions::windows, "Search window (odd, in [3, 61]) per patch scale, coarse to fine.")
      .field("rigid_iterations", &FitOptions::rigid_iterations, "Pose-only steps at the start of each level.")
      .field("iterations", &FitOptions::iterations, "Full (pose and shape) steps per level, 1 to 100.")
      .field("prior_weight", &FitOptions::prior_weight, "Weight of the shape prior (1: the paper's eq. 6).")
      .field("clamp_sd", &FitOptions::clamp_sd, "Shape parameters are clamped to this many standard deviations.")
      .field("shape_modes", &FitOptions::shape_modes,
             "The fit moves the first this many shape modes, the others stay at the start's (0: all).")
      .field("tolerance", &FitOptions::tolerance, "A level stops when no landmark moves more than this.")
      .field("approximation", &FitOptions::approximation, "The response-map approximation (ResponseApproximation).")
      .field("final_approximation", &FitOptions::final_approximation, "The approximation of the finest level.")
      .field("covariance_floor", &FitOptions::covariance_floor, "Gaussian: added to every covariance (px^2).")
      .field("subpixel_peak", &FitOptions::subpixel_peak, "Gaussian: refine the peak by a parabola.")
      .field("kde_sigma", &FitOptions::kde_sigma, "KDE mean-shift: the kernel's standard deviation.")
      .field("temperatures", &FitOptions::temperatures,
             "Per level (the last repeats): above 1 flattens the calibrated response maps.")
      .field("parallel", &FitOptions::parallel, "Compute the landmarks' response maps in parallel (OpenMP).")
      .field("method", &FitOptions::method, "The objective (FitMethod or its word).")
      .field("texture_weight", &FitOptions::texture_weight, "w of eq. 8, in [0, 1].")
      .field("adaptive_texture_weight", &FitOptions::adaptive_texture_weight,
             "The paper's eq. 18: the texture weight grows as the texture comes to match.")
      .field("texture_weight_update_iterations", &FitOptions::texture_weight_update_iterations,
             "Adaptive weight: stop updating it after this many texture steps (0: never).")
      .field("texture_scaling", &FitOptions::texture_scaling, "How K of eq. 8 is chosen (TextureScaling).")
      .field("texture_scale_factor", &FitOptions::texture_scale_factor, "A constant factor on K (experiments).")
      .field("texture_levels", &FitOptions::texture_levels, "The texture term is used at this many finest levels.")
      .field("texture_modes", &FitOptions::texture_modes, "Project-out: appearance modes projected out (0: all).")
      .field("texture_blur", &FitOptions::texture_blur, "Smoothing of the image the texture is sampled from.")
      .field("texture_descent", &FitOptions::texture_descent, "The texture term's step (TextureDescent).");
}

}  // namespace facetrack::python
