# Audio analysis: spectrograms (FFTW), librosa-compatible onsets, amplitude, per-motion-frame features.
# FFTW stays private: no public header includes fftw3.h.
sh_library(NAME audio DIR ${CMAKE_CURRENT_SOURCE_DIR}
  DEPS sh::core Eigen3::Eigen
  PRIVATE_DEPS PkgConfig::FFTW)
