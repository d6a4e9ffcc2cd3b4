sh_tool(JOB sim-bridge SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp DEPS sh::deploy sh::sim sh::core CLI11::CLI11)
