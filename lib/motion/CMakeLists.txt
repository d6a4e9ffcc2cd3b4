sh_library(NAME motion DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS Eigen3::Eigen)
