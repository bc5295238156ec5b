# End-to-end tests of the command-line tools: they run the built executables.
facetrack_add_test(NAME test_apps SOURCES test_ft_train.cpp test_ft_eval.cpp test_ft_track.cpp test_ft_track_video.cpp test_ft_track_anywhere.cpp
  LIBS opencv_videoio opencv_imgproc LABELS apps)
add_dependencies(test_apps ft-train ft-inspect ft-eval ft-track)
target_compile_definitions(test_apps PRIVATE FACETRACK_BIN_DIR="${PROJECT_BINARY_DIR}/bin")

# The tools' shared code (apps/common), linked directly.
facetrack_add_test(NAME test_app_common SOURCES test_line_plot.cpp test_output_checks.cpp test_staged_outputs.cpp LIBS ft_app_common opencv_imgproc opencv_imgcodecs
  LABELS apps)
