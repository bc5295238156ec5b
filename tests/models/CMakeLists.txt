facetrack_add_test(NAME test_models
  SOURCES test_shape_model.cpp test_warp.cpp test_texture_model.cpp test_texture_regressor.cpp
  LABELS models)
