#include "sh/core/tool.h"

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>

#include "sh/core/error.h"

namespace sh {

int run_tool(const std::string& tool_name, const std::function<int()>& body) {
  try {
    return body();
  } catch (const Error& e) {
    std::fprintf(stderr, "%s: error: %s\n", tool_name.c_str(), e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", tool_name.c_str(), e.what());
  }
  return 1;
}

std::string shared_dir() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("SH_SHARED_DIR"); env && *env) {
    return fs::is_directory(env) ? std::string(env) : std::string();
  }
#ifdef SH_DEFAULT_SHARED_DIR
  if (fs::is_directory(SH_DEFAULT_SHARED_DIR)) return SH_DEFAULT_SHARED_DIR;
#endif
  return "";
}

}  // namespace sh
