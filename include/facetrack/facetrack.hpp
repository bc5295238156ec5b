#pragma once
// Everything facetrack offers, for programs that would rather not pick headers one by one. The
// modules, in their dependency order (docs/architecture.md):
//   core      geometry, landmarks, images, datasets, the model-file container, evaluation, CSVs,
//             and safe file input and output
//   models    the shape model, the piecewise-affine warp, the texture model and its regressor
//   patches   the reference frames and the patch experts
//   fit       the CLM / CLM+AAM fitter
//   track     detection, initialisation, still-image alignment, video tracking, head pose
//   retarget  avatars, key shapes, the animation prior, blendshape retargeting, rendering, glTF
//   live      live output: the eased face, the VMC protocol (OSC), the Live Link Face CSV, pacing
// Each header can also be included on its own, as <facetrack/<module>/<name>.hpp>.

#include "facetrack/core/dataset.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/evaluation.hpp"
#include "facetrack/core/geometry.hpp"
#include "facetrack/core/geometry3d.hpp"
#include "facetrack/core/image.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/core/results_csv.hpp"
#include "facetrack/core/tracking_csv.hpp"

#include "facetrack/models/model_figures.hpp"
#include "facetrack/models/piecewise_affine_warp.hpp"
#include "facetrack/models/shape_model.hpp"
#include "facetrack/models/shape_model_training.hpp"
#include "facetrack/models/texture_model.hpp"
#include "facetrack/models/texture_model_training.hpp"
#include "facetrack/models/texture_regressor.hpp"

#include "facetrack/patches/patch_expert_training.hpp"
#include "facetrack/patches/patch_experts.hpp"
#include "facetrack/patches/reference_frame.hpp"

#include "facetrack/fit/fitter.hpp"
#include "facetrack/fit/texture_regressor_training.hpp"

#include "facetrack/track/drawing.hpp"
#include "facetrack/track/face_detector.hpp"
#include "facetrack/track/face_initialiser.hpp"
#include "facetrack/track/face_model.hpp"
#include "facetrack/track/face_model_training.hpp"
#include "facetrack/track/head_pose.hpp"
#include "facetrack/track/image_aligner.hpp"
#include "facetrack/track/profile_views.hpp"
#include "facetrack/track/start_regressor.hpp"
#include "facetrack/track/tracker.hpp"

#include "facetrack/retarget/animation_prior.hpp"
#include "facetrack/retarget/animation_prior_training.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/avatar_render.hpp"
#include "facetrack/retarget/gltf_animation.hpp"
#include "facetrack/retarget/key_shapes.hpp"
#include "facetrack/retarget/landmark_model_3d.hpp"
#include "facetrack/retarget/landmark_weights.hpp"
#include "facetrack/retarget/retargeter.hpp"
#include "facetrack/retarget/sequence_retargeter.hpp"
#include "facetrack/retarget/pose_fit.hpp"

#include "facetrack/live/live_face.hpp"
#include "facetrack/live/livelink_csv.hpp"
#include "facetrack/live/pacing.hpp"
#include "facetrack/live/vmc.hpp"
