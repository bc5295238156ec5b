# Benchmarks print the figures quoted in docs/results.md (each names its command there).
add_executable(bench_shape_model bench_shape_model.cpp)
target_link_libraries(bench_shape_model PRIVATE facetrack::facetrack)
