# Live output: what a receiving application gets per frame (the eased face), the VMC protocol
# over OSC/UDP (liblo), the Live Link Face CSV, real-time pacing and latency.
facetrack_add_library(NAME facetrack_live
  SOURCES live_face.cpp vmc.cpp livelink_csv.cpp pacing.cpp
  PUBLIC_DEPS facetrack_core Eigen3::Eigen
  PRIVATE_DEPS ${LIBLO_LIBRARY})
target_include_directories(facetrack_live PRIVATE ${LIBLO_INCLUDE_DIR})
