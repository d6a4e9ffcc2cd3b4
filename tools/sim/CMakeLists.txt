sh_tool(JOB sim SOURCES main.cpp DEPS sh::control sh::sim sh::robot sh::io sh::core CLI11::CLI11)
