sh_tool(JOB eval SOURCES main.cpp DEPS sh::eval sh::fgd sh::datasets sh::body sh::core CLI11::CLI11)
