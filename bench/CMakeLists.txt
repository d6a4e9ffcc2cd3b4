# Speed goals live here: each benchmark prints its figure; none is a pass/fail unit test.
add_executable(bench_motion motion_bench.cpp)
target_link_libraries(bench_motion PRIVATE sh::motion sh::body benchmark::benchmark)
set_target_properties(bench_motion PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bench")

add_executable(bench_audio audio_bench.cpp)
target_link_libraries(bench_audio PRIVATE sh::audio benchmark::benchmark)
set_target_properties(bench_audio PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bench")
