sh_tool(JOB deploy SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp
        DEPS sh::deploy sh::live sh::control sh::retarget sh::robot sh::body sh::io sh::core CLI11::CLI11)
if(TARGET socialhumanoid-deploy)
  target_compile_definitions(socialhumanoid-deploy PRIVATE SH_DEMO_MODEL_DIR="${CMAKE_SOURCE_DIR}/models/demo")
endif()
