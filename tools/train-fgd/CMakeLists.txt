sh_tool(JOB train-fgd SOURCES main.cpp DEPS sh::fgd sh::core CLI11::CLI11)
