sh_tool(JOB generate SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp DEPS sh::generate sh::body sh::datasets sh::io sh::motion sh::core CLI11::CLI11)
