sh_library(NAME io DIR ${CMAKE_CURRENT_SOURCE_DIR}
  DEPS sh::core sh::motion nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::LIBZIP PkgConfig::SNDFILE PkgConfig::SOXR yaml-cpp ZLIB::ZLIB)
