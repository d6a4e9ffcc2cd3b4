sh_library(NAME core DIR ${CMAKE_CURRENT_SOURCE_DIR}
  DEPS nlohmann_json::nlohmann_json
  PRIVATE_DEPS ${CMAKE_DL_LIBS} OpenMP::OpenMP_CXX)
# Where the tools look for ../shared when $SH_SHARED_DIR is not set.
target_compile_definitions(sh_core PRIVATE SH_DEFAULT_SHARED_DIR="${SH_SHARED_DIR}")
