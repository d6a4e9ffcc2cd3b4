# Whole-body control of the G1: reference queue, built-in balance + tracking controller, ONNX
# policy runner (OpenCV dnn, CPU), safety monitor, and the closed loop against lib/sim.
find_package(OpenCV REQUIRED COMPONENTS core dnn)
sh_library(NAME control DIR ${CMAKE_CURRENT_SOURCE_DIR}
           DEPS sh::sim sh::robot sh::io sh::motion sh::core Eigen3::Eigen nlohmann_json::nlohmann_json
           PRIVATE_DEPS ${OpenCV_LIBS})
target_include_directories(sh_control PRIVATE ${OpenCV_INCLUDE_DIRS})
