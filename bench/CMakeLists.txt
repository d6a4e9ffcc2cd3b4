# Speed goals live here: each benchmark prints its figure; none is a pass/fail unit test. Every
# benchmark's header names the CPU and its features (machine_context.h).
add_library(sh_bench_main STATIC bench_main.cpp)
target_link_libraries(sh_bench_main PUBLIC sh::core benchmark::benchmark)
add_executable(bench_motion motion_bench.cpp)
target_link_libraries(bench_motion PRIVATE sh::motion sh::body sh_bench_main)
set_target_properties(bench_motion PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bench")

add_executable(bench_audio audio_bench.cpp)
target_link_libraries(bench_audio PRIVATE sh::audio sh_bench_main)
set_target_properties(bench_audio PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bench")

foreach(_b robot retarget nn)
  if(TARGET sh_${_b} AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${_b}_bench.cpp")
    add_executable(bench_${_b} ${_b}_bench.cpp)
    target_link_libraries(bench_${_b} PRIVATE sh::${_b} sh::datasets sh::body sh_bench_main)
    set_target_properties(bench_${_b} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bench")
  endif()
endforeach()

if(TARGET sh_nn AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/gen_bench.cpp")
  add_executable(bench_gen gen_bench.cpp)
  target_link_libraries(bench_gen PRIVATE sh::nn benchmark::benchmark)
  set_target_properties(bench_gen PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bench")
endif()

if(TARGET sh_control AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/sim_bench.cpp")
  add_executable(bench_sim sim_bench.cpp)
  target_link_libraries(bench_sim PRIVATE sh::control sh::sim sh_bench_main)
  set_target_properties(bench_sim PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bench")
endif()

if(TARGET sh_render AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/render_bench.cpp")
  add_executable(bench_render render_bench.cpp)
  target_link_libraries(bench_render PRIVATE sh::render sh_bench_main)
  set_target_properties(bench_render PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bench")
endif()

# Marker cleaning and SMPL-X fitting: one executable from every mocap_*_bench.cpp.
file(GLOB _mocap_bench CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/mocap_*_bench.cpp")
if(TARGET sh_mocap AND _mocap_bench)
  add_executable(bench_mocap ${_mocap_bench})
  target_link_libraries(bench_mocap PRIVATE sh::mocap sh::datasets sh::body sh_bench_main)
  set_target_properties(bench_mocap PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bench")
endif()

if(TARGET sh_deploy AND TARGET sh_live AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/deploy_bench.cpp")
  add_executable(bench_deploy deploy_bench.cpp)
  target_link_libraries(bench_deploy PRIVATE sh::deploy sh::live sh::control sh::core benchmark::benchmark)
  target_compile_definitions(bench_deploy PRIVATE SH_DEMO_MODEL_DIR="${CMAKE_SOURCE_DIR}/models/demo")
  set_target_properties(bench_deploy PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bench")
endif()
