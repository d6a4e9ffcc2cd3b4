# The G1 over DDS: unitree_hg messages from our own IDL (idlc at build time), the CRC, a
# CycloneDDS participant with latest-value readers, the MotionSwitcher RPC, the deploy runtime
# (a 500 Hz writer and a 50 Hz control thread around lib/control's controller and safety
# monitor), and the MuJoCo bridge that speaks the same topics.
find_package(CycloneDDS REQUIRED)
find_package(Threads REQUIRED)
idlc_generate(TARGET sh_deploy_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/idl/unitree_hg.idl
              ${CMAKE_CURRENT_SOURCE_DIR}/idl/unitree_api.idl DEFAULT_EXTENSIBILITY final)
sh_library(NAME deploy DIR ${CMAKE_CURRENT_SOURCE_DIR}
           DEPS sh::control sh::sim sh::robot sh::io sh::motion sh::core CycloneDDS::ddsc Eigen3::Eigen
                nlohmann_json::nlohmann_json
           PRIVATE_DEPS sh_deploy_idl Threads::Threads)
# The generated message structs are part of the public wire header.
target_include_directories(sh_deploy PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
