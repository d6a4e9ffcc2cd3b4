// What every tool's main() shares: error reporting and exit codes.
//
// run_tool() calls body(); sh::Error and other exceptions are printed as
// "<tool>: error: <message>" on stderr and give exit code 1; CLI11 parse errors give 2.
#pragma once

#include <functional>
#include <string>

namespace sh {

int run_tool(const std::string& tool_name, const std::function<int()>& body);

// The shared data folder (../shared beside the project, or $SH_SHARED_DIR); empty if absent.
std::string shared_dir();

}  // namespace sh
