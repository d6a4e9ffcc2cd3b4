# The BEAT2 clip is retargeted in-process with lib/retarget (as `socialhumanoid retarget` does).
# The ONNX test nets are made by make_tiny_policy.py with Debian's python3-torch / python3-onnx
# (the system interpreter: a pyenv python3 earlier on PATH usually lacks them).
find_program(SH_SYSTEM_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SH_SYSTEM_PYTHON3)
  find_program(SH_SYSTEM_PYTHON3 NAMES python3)
endif()
sh_test(NAME control DIR ${CMAKE_CURRENT_SOURCE_DIR}
        DEPS sh::control sh::sim sh::retarget sh::robot sh::body sh::datasets sh::io sh::core)
if(TARGET test_control)
  target_compile_definitions(test_control PRIVATE
    SH_TEST_PYTHON3="${SH_SYSTEM_PYTHON3}"
    SH_TINY_POLICY_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/make_tiny_policy.py"
    SH_ONNX_CACHE_DIR="${CMAKE_CURRENT_BINARY_DIR}/onnx_nets")
  add_dependencies(test_control socialhumanoid-sim)
endif()
