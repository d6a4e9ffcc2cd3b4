# Test helpers: where the shared data is, temporary folders, running tools.
add_library(sh_testing STATIC testing/testing.cpp)
add_library(sh::testing ALIAS sh_testing)
target_include_directories(sh_testing PUBLIC testing/include)
target_link_libraries(sh_testing PUBLIC GTest::gtest sh::core)

sh_test(NAME core DIR ${CMAKE_CURRENT_SOURCE_DIR}/core DEPS sh::core)
sh_test(NAME motion DIR ${CMAKE_CURRENT_SOURCE_DIR}/motion DEPS sh::motion)
sh_test(NAME io DIR ${CMAKE_CURRENT_SOURCE_DIR}/io DEPS sh::io)
sh_test(NAME body DIR ${CMAKE_CURRENT_SOURCE_DIR}/body DEPS sh::body)
sh_test(NAME datasets DIR ${CMAKE_CURRENT_SOURCE_DIR}/datasets DEPS sh::datasets sh::body)
sh_test(NAME audio DIR ${CMAKE_CURRENT_SOURCE_DIR}/audio DEPS sh::audio sh::io)
sh_test(NAME eval DIR ${CMAKE_CURRENT_SOURCE_DIR}/eval DEPS sh::eval sh::datasets sh::body sh::io)
add_dependencies(test_eval socialhumanoid-eval socialhumanoid-train-fgd)
foreach(_t mocap speech synthetic robot retarget nn generate clips sim control deploy fgd render)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${_t}/CMakeLists.txt")
    add_subdirectory(${_t})
  endif()
endforeach()

# The tools, run as a user runs them (exit codes, messages, reports, nothing half-written).
sh_test(NAME tools DIR ${CMAKE_CURRENT_SOURCE_DIR}/tools DEPS sh::io sh::datasets)
add_dependencies(test_tools socialhumanoid socialhumanoid-data socialhumanoid-motion socialhumanoid-doctor socialhumanoid-demo)

# libtorch itself: the one test that includes torch/torch.h for now (slow to compile).
sh_test(NAME torch DIR ${CMAKE_CURRENT_SOURCE_DIR}/torch DEPS sh::core ${TORCH_LIBRARIES})
target_compile_options(test_torch PRIVATE ${TORCH_CXX_FLAGS})
