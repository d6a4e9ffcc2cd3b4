sh_tool(JOB train-gen SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp DEPS sh::nn sh::io sh::core CLI11::CLI11)
