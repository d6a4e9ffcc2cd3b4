sh_tool(JOB rvq SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp DEPS sh::nn sh::clips sh::datasets sh::body sh::io sh::motion sh::core CLI11::CLI11)
