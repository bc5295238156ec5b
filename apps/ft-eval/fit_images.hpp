#pragma once
// ft-eval's fitting mode (--images): fits every labelled image with each requested method, so
// that the methods are compared on the same model and images in one command (the comparison of
// issue 4 and the paper's Fig. 6). Each method chooses its box as ft-track does
// (fit_detected_face: the same detector's boxes, the first whose fit is sure of a face), so where
// the first box's fit is sure, as on most photos, they start from the same detection.

#include <filesystem>
#include <string>
#include <vector>

#include "evaluate.hpp"
#include "facetrack/fit/fitter.hpp"
#include "facetrack/track/image_aligner.hpp"

namespace facetrack::eval {

struct FitImagesOptions {
  std::filesystem::path model;       // empty: the shipped model
  std::filesystem::path images;      // a folder, an image, or a list file
  std::filesystem::path image_root;  // what relative names in a list are relative to
  std::vector<FitMethod> methods{FitMethod::ClmAam};
  FitOptions fit;             // each method's fit: these options with its method
  bool profile_views = true;  // the still-image profile second pass, as ft-track
  double profile_yaw = 25.0;
  std::filesystem::path landmarks_3d;  // the head pose for that pass
  int threads = 1;                     // images fitted in parallel (OpenMP)
  // With a model that has a landmark refiner: each method gives two rows, the fit alone and the
  // fit refined (what ft-track writes). False: the fit alone.
  bool refine = true;
  MirroredFitOptions mirrored_fit;           // each photo fitted mirrored too, as ft-track does
  FineTextureStepOptions fine_texture_step;  // each fit ended with the fine texture step, as ft-track does
  ResponseMapStepOptions response_map_step;  // and then the response maps' regressor
};

struct FitEvaluation {
  std::string label;  // "fit:clm+aam", "fit:clm+aam+refiner"
  CsvEvaluation evaluation;
};

// One evaluation per method in the order of options.methods, each followed by its refined one
// when the model has a refiner. A missing truth file is an Error naming it unless skip_missing
// (the row is then left out); an unreadable image is an Error.
std::vector<FitEvaluation> fit_and_evaluate(const FitImagesOptions& options, TruthFolder& truth, bool skip_missing);

}  // namespace facetrack::eval
