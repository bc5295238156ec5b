facetrack_add_library(NAME facetrack_fit
  SOURCES fitter.cpp fine_texture_step.cpp response_map_regressor.cpp response_map_regressor_training.cpp
          response_targets.cpp texture_term.cpp texture_regressor_training.cpp
  PUBLIC_DEPS facetrack_patches facetrack_models facetrack_core opencv_core
  PRIVATE_DEPS opencv_imgproc OpenMP::OpenMP_CXX)

# Parallelism is explicit (OpenMP over landmarks); Eigen must not start threads inside a fit.
target_compile_definitions(facetrack_fit PRIVATE EIGEN_DONT_PARALLELIZE)
