# libFuzzer harnesses for every reader of outside data (fuzz/README.md). Built only with
# FACETRACK_BUILD_FUZZERS (clang), in their own build folder: scripts/fuzz.sh.
set(facetrack_fuzzers
  fuzz_model_file fuzz_face_model fuzz_animation_prior fuzz_pts fuzz_tracking_csv fuzz_results_csv
  fuzz_obj_avatar fuzz_landmark_indices fuzz_gltf_avatar)
foreach(harness ${facetrack_fuzzers})
  add_executable(${harness} ${harness}.cpp)
  target_link_libraries(${harness} PRIVATE facetrack::facetrack ZLIB::ZLIB)
  target_link_options(${harness} PRIVATE -fsanitize=fuzzer)
endforeach()

# The seed corpora, made at fuzz time from models/ and the shared data.
add_executable(make_fuzz_seeds make_fuzz_seeds.cpp)
target_link_libraries(make_fuzz_seeds PRIVATE facetrack::facetrack TinyGLTF::TinyGLTF ZLIB::ZLIB)

add_custom_target(fuzzers DEPENDS ${facetrack_fuzzers} make_fuzz_seeds)
