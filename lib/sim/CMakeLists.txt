# The G1 in MuJoCo 2.2.2 (Debian's libmujoco-dev): model building (built-in description or the
# official MJCF adapted at load time), the 500 Hz PD torque loop, the robot's state (LowState),
# and MP4 videos (MuJoCo's renderer in OSMesa, OpenCV's VideoWriter).
# find_package(mujoco) needs libqhull-dev for its imported target (stack-feasibility.md 3).
find_package(mujoco REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc videoio)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
sh_library(NAME sim DIR ${CMAKE_CURRENT_SOURCE_DIR}
           DEPS sh::robot sh::motion sh::core Eigen3::Eigen mujoco::mujoco
           PRIVATE_DEPS PkgConfig::OSMESA ${OpenCV_LIBS})
target_include_directories(sh_sim PRIVATE ${OpenCV_INCLUDE_DIRS})
