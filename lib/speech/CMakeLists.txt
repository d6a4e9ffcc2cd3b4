# Text-to-speech through libespeak-ng, in memory (no sound device), resampled to 16 kHz by lib/io.
# espeak-ng stays private: no public header includes speak_lib.h.
pkg_check_modules(ESPEAK REQUIRED IMPORTED_TARGET espeak-ng)
sh_library(NAME speech DIR ${CMAKE_CURRENT_SOURCE_DIR}
  DEPS sh::core sh::io
  PRIVATE_DEPS PkgConfig::ESPEAK)
