# The BEAT2 metrics: Frechet distance, beat consistency, L1 diversity, and the motion-only emotion
# classifier (OpenCV's random forest).
find_package(OpenCV REQUIRED COMPONENTS core ml)
sh_library(NAME eval DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS sh::datasets sh::audio sh::body sh::io sh::motion sh::core Eigen3::Eigen
           PRIVATE_DEPS opencv_core opencv_ml)
# The FGD extractor needs libtorch and lib/nn's checkpoints.
if(TARGET sh_nn)
  add_subdirectory(fgd)
endif()
