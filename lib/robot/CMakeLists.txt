# Robot models (built-in G1, URDF / MJCF loaders), FK and Jacobians. MuJoCo is not linked here:
# it is only the reference the tests compare against.
pkg_check_modules(TINYXML2 REQUIRED IMPORTED_TARGET tinyxml2)
sh_library(NAME robot DIR ${CMAKE_CURRENT_SOURCE_DIR}
           DEPS sh::motion sh::core Eigen3::Eigen
           PRIVATE_DEPS PkgConfig::TINYXML2)
