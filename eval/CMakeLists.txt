# The BEAT2 metrics (torch-free): Frechet distance, beat consistency, L1 diversity.
sh_library(NAME eval DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS sh::audio sh::motion sh::core Eigen3::Eigen)
