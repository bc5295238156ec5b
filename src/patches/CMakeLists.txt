find_library(LIBLINEAR_LIBRARY NAMES linear REQUIRED)
facetrack_add_library(NAME facetrack_patches
  SOURCES reference_frame.cpp patch_experts.cpp patch_expert_training.cpp linear_svm.cpp neural_expert.cpp cross_correlation.cpp logistic.cpp
  PUBLIC_DEPS facetrack_models opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs ${LIBLINEAR_LIBRARY} OpenMP::OpenMP_CXX)
