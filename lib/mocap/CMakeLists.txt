# Marker cleaning and SMPL-X fitting (Ceres 2.1, Debian's libceres-dev).
find_package(Ceres 2.1 REQUIRED)
sh_library(NAME mocap DIR ${CMAKE_CURRENT_SOURCE_DIR}
  DEPS sh::datasets sh::body sh::io sh::motion sh::core
  PRIVATE_DEPS Ceres::ceres PkgConfig::SNDFILE)
