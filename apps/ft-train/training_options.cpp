#include "training_options.hpp"

#include "cli_options.hpp"  // add_choice_option

namespace facetrack::apps {

void bind_model_options(const Bind& bind, FaceModelTrainingOptions& o) {
  bind("--shape-variance", o.shape.variance_fraction, "Shape PCA: fraction of variance kept");
  bind("--shape-max-modes", o.shape.max_modes, "Shape PCA: at most this many modes (0: no limit)");
  bind("--texture-variance", o.texture.variance_fraction, "Texture PCA: fraction of variance kept");
  bind("--texture-max-modes", o.texture.max_modes, "Texture PCA: at most this many modes (0: no limit)");
  bind("--texture-iod", o.texture.frame_inter_ocular, "Texture frame resolution: pixels between the outer eye corners");
  apps::add_choice_option(bind.app, "--texture-region", o.texture.region,
                          "Texture model region: eyes-lips (the paper's) or face (all 68 landmarks' hull; try it "
                          "with --texture-iod 20, docs/results.md)");
  bind("--texture-margin", o.texture.region_margin, "Texture regions grown by this fraction of the IOD");
  bind("--patch-scales", o.patches.scales, "Patch expert reference scales, coarse to fine, as IODs in pixels");
  bind("--patch-size", o.patches.patch_size, "Patch expert size in pixels (odd)");
  bind("--patch-channels", o.patches.channels,
       "Patch expert features: 1 = grey levels, 2 = grey + gradient magnitude, 4-6 = those + 2-4 gradient orientation "
       "bins");
  bind("--still-patch-channels", o.still_patch_channels,
       "Patch experts for still images and the tracker's fits after a detection, trained again with this many "
       "feature channels (the tracker's frame-to-frame fits keep --patch-channels'); 0, or the same as "
       "--patch-channels with no --still-patch-hidden-units: none");
  bind("--still-patch-hidden-units", o.still_patch_hidden_units,
       "Still-image patch experts with this many hidden units each (nonlinear experts, trained by Adam on the "
       "log-loss; docs/results.md); 0: linear SVMs");
  bind("--scale-jitter", o.patches.scale_jitter, "Patch expert training faces rescaled by up to this fraction");
  bind("--rotation-jitter", o.patches.rotation_jitter, "Patch expert training faces rotated by up to this (radians)");
  bind("--svm-cost", o.patches.svm_cost, "Linear SVM cost C of the patch experts");
  bind("--close-negatives", o.patches.close_negatives, "Negatives 1.5-4 reference px from each landmark, per image");
  bind("--near-negatives", o.patches.near_negatives, "Negatives 4-10 px from each landmark, per image");
  bind("--far-negatives", o.patches.far_negatives, "Negatives 10-20 px from each landmark, per image");
  PatchAugmentationOptions& augment = o.patches.augmentation;
  bind("--augment-copies", augment.copies,
       "Patch experts: warped copies of each training face and mirror, each with its own pose and appearance change");
  bind("--augment-shading", augment.max_shading, "Patch experts: side lighting, a linear ramp of up to 1 +- this");
  bind("--augment-gamma", augment.max_gamma, "Patch experts: gamma drawn in [1/this, this] (1: none)");
  bind("--augment-blur", augment.max_blur, "Patch experts: Gaussian blur of sigma up to this (frame px)");
  bind("--augment-noise", augment.max_noise, "Patch experts: Gaussian noise of sd up to this (grey levels)");
  bind("--augment-jpeg", augment.min_jpeg_quality,
       "Patch experts: JPEG re-compression at quality [this, 95] (0: none)");
  bind("--profile-yaw", o.profile_views.min_yaw_degrees,
       "Profile views: train them on the faces turned beyond this yaw (degrees), either way");
  bind("--profile-min-faces", o.profile_views.min_faces,
       "Profile views: train none when fewer faces than this are turned that far");
  bind.no("--no-profile-views", o.train_profile_views, "Train no profile views (frontal patch experts only)");
  bind("--cascade", o.detector.frontal_cascade, "OpenCV cascade of the frontal face detector");
}

void bind_regressor_options(const Bind& bind, FaceModelTrainingOptions& o) {
  TextureRegressorTrainingOptions& texture = o.texture_regressor;
  bind("--texture-regressor-starts", texture.starts_per_face,
       "Texture regressor: CLM fits per training face and per mirror, from starts near the truth");
  bind("--texture-regressor-occluded-starts", texture.occluded_starts_per_face,
       "Texture regressor: more fits per face and mirror with the lower face behind a synthetic occluder");
  bind("--texture-regressor-ridge", texture.ridge, "Texture regressor: ridge strength, relative to features' energy");
  bind("--texture-regressor-iod", texture.texture.frame_inter_ocular,
       "Texture regressor: its texture frame's IOD (px)");
  bind.no("--no-texture-regressor-histograms", texture.features.gradient_histograms,
          "Texture regressor: read the texture's intensities only, without its gradient histograms");
  bind("--texture-regressor-cell", texture.features.cell_size, "Texture regressor: histogram cell side (frame px)");
  bind("--texture-regressor-bins", texture.features.orientation_bins,
       "Texture regressor: orientation bins of a gradient histogram (over 180 degrees)");
  bind("--texture-regressor-histogram-weight", texture.features.histogram_weight,
       "Texture regressor: scale of the gradient histograms against the intensities");
  bind("--texture-regressor-shape-weight", texture.features.shape_weight,
       "Texture regressor: scale of the fitted shape (in IODs) as features beside the texture; 0: not read");
  bind.no("--no-texture-regressor", o.train_texture_regressor,
          "Do not train the texture regressor (clm+aam then takes the paper's project-out step)");
  TextureRegressorTrainingOptions& fine = o.fine_texture_regressor;
  bind("--fine-texture-regressor-starts", fine.starts_per_face,
       "Fine texture regressor: clm+aam fits per training face and per mirror, from starts near the truth");
  bind("--fine-texture-regressor-occluded-starts", fine.occluded_starts_per_face,
       "Fine texture regressor: more fits per face and mirror with the lower face behind a synthetic occluder");
  bind("--fine-texture-regressor-ridge", fine.ridge,
       "Fine texture regressor: ridge strength, relative to features' energy");
  bind("--fine-texture-regressor-iod", fine.texture.frame_inter_ocular,
       "Fine texture regressor: its texture frame's IOD (px)");
  bind("--fine-texture-regressor-cell", fine.features.cell_size,
       "Fine texture regressor: histogram cell side (frame px)");
  bind("--fine-texture-regressor-shape-weight", fine.features.shape_weight,
       "Fine texture regressor: scale of the fitted shape (in IODs) as features beside the texture; 0: not read");
  bind.no("--no-fine-texture-regressor", o.train_fine_texture_regressor,
          "Do not train the fine texture regressor (the still-image fit then ends with the texture regressor's step)");
  ResponseMapRegressorTrainingOptions& maps = o.response_map_regressor;
  bind("--response-map-window", maps.window, "Response maps' regressor: each landmark's map side (odd, frame px)");
  bind("--response-map-scale", maps.scale,
       "Response maps' regressor: the still-image patch scale it reads (0 = coarsest; -1: the finest)");
  bind("--response-map-ridge", maps.ridge,
       "Response maps' regressor: ridge strength, relative to the mean diagonal of the features' X'X");
  bind.no("--no-response-map-regressor", o.train_response_map_regressor,
          "Do not train the response maps' regressor (the fits from a detection then end with the fine texture step)");
  StartRegressorOptions& start = o.start_regressor;
  bind("--start-global-stages", start.global_stages, "Start regressor: stages on the HOG of the whole face crop");
  bind("--start-crop", start.crop_size, "Start regressor: global crop size in pixels (multiple of 8)");
  bind("--start-face-fraction", start.face_fraction, "Start regressor: mean face size / global crop size");
  bind("--start-local-stages", start.local_stages, "Start regressor: then stages on HOG blocks around the landmarks");
  bind("--start-local-crop", start.local_crop_size, "Start regressor: local crop size in pixels (multiple of 8)");
  bind("--start-local-face-fraction", start.local_face_fraction, "Start regressor: mean face size / local crop size");
  bind("--start-modes", start.shape_modes, "Start regressor: shape parameters predicted");
  bind("--start-samples", start.starts_per_face,
       "Start regressor: starts per face (the detector's and perturbed ones)");
  bind.no("--no-start-regressor", o.train_start_regressor,
          "Train no start regressor (the fitter starts from the box placement alone)");
  LandmarkRefinerTrainingOptions& refiner = o.landmark_refiner;
  bind("--refiner-levels", refiner.levels, "Landmark refiner: levels of the cascade");
  bind("--refiner-trees", refiner.trees_per_level, "Landmark refiner: regression trees per level");
  bind("--refiner-depth", refiner.tree_depth, "Landmark refiner: depth of each tree");
  bind("--refiner-pixels", refiner.feature_pool_size, "Landmark refiner: pixels each level samples");
  bind("--refiner-fits", refiner.fits_per_face,
       "Landmark refiner: still-image fits per training face and per mirror, from starts near the truth");
  bind("--refiner-nu", refiner.nu, "Landmark refiner: shrinkage of each tree's leaves");
  bind("--refiner-folds", refiner.cross_fit_folds,
       "Landmark refiner: fit each fold of the faces with parts trained on the others (1: the model's own parts)");
  bind.app.add_flag("--landmark-refiner", o.train_landmark_refiner,
                    "Also train the landmark refiner, the regression trees run after every fit (off by default: "
                    "docs/results.md, \"Refinement after the fit\")");
}

}  // namespace facetrack::apps
