sh_test(NAME nn DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS sh::nn sh::clips sh::datasets sh::body sh::io sh::motion sh::core)
# The tool tests run the built tools.
add_dependencies(test_nn socialhumanoid socialhumanoid-train-rvq socialhumanoid-rvq)
target_compile_definitions(test_nn PRIVATE SH_NN_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
# The denoiser and its objectives and samplers: a separate executable (its own folder, so
# test_nn's source glob does not pick it up).
sh_test(NAME denoiser DIR ${CMAKE_CURRENT_SOURCE_DIR}/denoiser DEPS sh::nn sh::core)
