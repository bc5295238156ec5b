facetrack_add_library(NAME facetrack_retarget
  SOURCES avatar.cpp avatar_gltf.cpp pose_fit.cpp landmark_weights.cpp landmark_model_3d.cpp key_shapes.cpp neutral_calibration.cpp
          synthetic_sequence.cpp
          animation_prior.cpp animation_prior_training.cpp retargeter.cpp sequence_retargeter.cpp landmark_smoothing.cpp avatar_render.cpp gltf_animation.cpp
          sequence_timeline.cpp box_qp.cpp
  PUBLIC_DEPS facetrack_core Eigen3::Eigen opencv_core
  PRIVATE_DEPS Ceres::ceres TinyGLTF::TinyGLTF opencv_imgproc opencv_ml OpenMP::OpenMP_CXX)
