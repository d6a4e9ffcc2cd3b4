# Off-screen rendering of human and robot (OSMesa, GL 3.3 core on llvmpipe), comparison videos
# (raw frames piped to the ffmpeg program, speech muxed in), BVH / GLB export (assimp), robot
# CSV, and plots (gnuplot). docs/rendering.md.
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(assimp REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
sh_library(NAME render DIR ${CMAKE_CURRENT_SOURCE_DIR}
           DEPS sh::retarget sh::robot sh::body sh::motion sh::io sh::core Eigen3::Eigen
           PRIVATE_DEPS PkgConfig::OSMESA assimp::assimp ${OpenCV_LIBS})
target_include_directories(sh_render PRIVATE ${OpenCV_INCLUDE_DIRS})
# Core-profile entry points (glCreateShader, VAOs) link straight against libOSMesa.
target_compile_definitions(sh_render PRIVATE GL_GLEXT_PROTOTYPES)
