facetrack_add_library(NAME facetrack_models
  SOURCES shape_model.cpp shape_model_training.cpp piecewise_affine_warp.cpp
          texture_model.cpp texture_model_training.cpp texture_regressor.cpp gradient_histograms.cpp model_figures.cpp
  PUBLIC_DEPS facetrack_core opencv_core
  PRIVATE_DEPS opencv_imgproc OpenMP::OpenMP_CXX)
