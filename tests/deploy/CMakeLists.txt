# The deploy stack: the wire format against vectors made from the published packing formats, DDS
# on loopback, and the deploy tool against the sim bridge (processes, each test on its own domain).
find_program(SH_SYSTEM_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
sh_test(NAME deploy DIR ${CMAKE_CURRENT_SOURCE_DIR}
        DEPS sh::deploy sh::live sh::control sh::sim sh::retarget sh::robot sh::body sh::datasets sh::io sh::core)
if(TARGET test_deploy)
  target_sources(test_deploy PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../control/test_refs.cpp)
  target_include_directories(test_deploy PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../control)
  target_compile_definitions(test_deploy PRIVATE
    SH_TEST_PYTHON3="${SH_SYSTEM_PYTHON3}"
    SH_WIRE_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/make_wire_vectors.py"
    SH_WIRE_VECTORS="${CMAKE_CURRENT_SOURCE_DIR}/wire_vectors.json"
    SH_DEMO_MODEL_DIR="${CMAKE_SOURCE_DIR}/models/demo")
  add_dependencies(test_deploy socialhumanoid-deploy socialhumanoid-sim-bridge)
endif()
