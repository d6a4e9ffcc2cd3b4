# One thin executable per job; `socialhumanoid <job>` runs `socialhumanoid-<job>`.
add_executable(socialhumanoid socialhumanoid/main.cpp)

sh_tool(JOB data SOURCES data/main.cpp DEPS sh::synthetic sh::datasets sh::io sh::core CLI11::CLI11)
sh_tool(JOB motion SOURCES motion/main.cpp DEPS sh::datasets sh::body sh::io sh::motion sh::core CLI11::CLI11)
sh_tool(JOB doctor SOURCES doctor/main.cpp DEPS sh::core CLI11::CLI11)
sh_tool(JOB demo SOURCES demo/main.cpp DEPS sh::datasets sh::body sh::io sh::motion sh::core CLI11::CLI11)
if(TARGET sh_retarget AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/retarget/main.cpp")
  sh_tool(JOB retarget SOURCES retarget/main.cpp DEPS sh::retarget sh::robot sh::datasets sh::body sh::io sh::motion sh::core CLI11::CLI11)
endif()
# Tools with their own CMakeLists.txt (those linking libtorch keep its flags to themselves).
foreach(_job train-rvq rvq sim eval train-fgd)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${_job}/CMakeLists.txt")
    add_subdirectory(${_job})
  endif()
endforeach()
