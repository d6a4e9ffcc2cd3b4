# One thin executable per job; `socialhumanoid <job>` runs `socialhumanoid-<job>`.
add_executable(socialhumanoid socialhumanoid/main.cpp)

sh_tool(JOB data SOURCES data/main.cpp DEPS sh::synthetic sh::datasets sh::io sh::core CLI11::CLI11)
sh_tool(JOB motion SOURCES motion/main.cpp DEPS sh::synthetic sh::datasets sh::body sh::io sh::motion sh::core CLI11::CLI11)
sh_tool(JOB mocap SOURCES mocap/main.cpp DEPS sh::mocap sh::datasets sh::body sh::io sh::motion sh::core CLI11::CLI11)
sh_tool(JOB doctor SOURCES doctor/main.cpp DEPS sh::nn sh::core CLI11::CLI11)
if(TARGET sh_generate AND TARGET sh_render)
  sh_tool(JOB demo SOURCES demo/main.cpp DEPS sh::generate sh::render sh::retarget sh::control sh::sim sh::robot sh::speech sh::synthetic
          sh::datasets sh::body sh::io sh::motion sh::core CLI11::CLI11)
  # The shipped demo generator (weights only; experiments/affect-generation/run.sh makes it).
  target_compile_definitions(socialhumanoid-demo PRIVATE SH_DEMO_MODEL_DIR="${CMAKE_SOURCE_DIR}/models/demo")
endif()
if(TARGET sh_retarget AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/retarget/main.cpp")
  sh_tool(JOB retarget SOURCES retarget/main.cpp DEPS sh::retarget sh::robot sh::datasets sh::body sh::io sh::motion sh::core CLI11::CLI11)
endif()
if(TARGET sh_render AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/render/main.cpp")
  sh_tool(JOB render SOURCES render/main.cpp DEPS sh::render sh::datasets sh::robot sh::body sh::io sh::core CLI11::CLI11)
endif()
# Tools with their own CMakeLists.txt (those linking libtorch keep its flags to themselves).
foreach(_job train-rvq rvq train-gen generate sim eval train-fgd deploy sim-bridge)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${_job}/CMakeLists.txt")
    add_subdirectory(${_job})
  endif()
endforeach()
