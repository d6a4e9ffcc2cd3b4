# Whole-body control of the G1: reference queue, the whole-body tracker (task-space inverse
# dynamics; MuJoCo computes its rigid-body dynamics, privately), the built-in baseline, the ONNX
# policy runner (OpenCV dnn, CPU), the safety monitor, and the closed loop against a
# robot::RobotIO (lib/sim implements it over MuJoCo, a DDS bridge over the network).
find_package(OpenCV REQUIRED COMPONENTS core dnn)
find_package(mujoco REQUIRED)
sh_library(NAME control DIR ${CMAKE_CURRENT_SOURCE_DIR}
           DEPS sh::robot sh::io sh::motion sh::core Eigen3::Eigen nlohmann_json::nlohmann_json
           PRIVATE_DEPS sh::sim mujoco::mujoco ${OpenCV_LIBS})
target_include_directories(sh_control PRIVATE ${OpenCV_INCLUDE_DIRS})
