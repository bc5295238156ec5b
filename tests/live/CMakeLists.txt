facetrack_add_test(NAME test_live SOURCES test_live_face.cpp test_vmc.cpp test_livelink_csv.cpp test_pacing.cpp
  LIBS ${LIBLO_LIBRARY} LABELS live)
target_include_directories(test_live PRIVATE ${LIBLO_INCLUDE_DIR})
