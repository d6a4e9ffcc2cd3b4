sh_test(NAME fgd DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS sh::fgd sh::eval sh::synthetic sh::datasets sh::nn ${TORCH_LIBRARIES})
target_include_directories(test_fgd PRIVATE ${CMAKE_SOURCE_DIR}/eval/fgd/src)
add_dependencies(test_fgd socialhumanoid-train-fgd)
