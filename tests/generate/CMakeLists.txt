sh_test(NAME generate DIR ${CMAKE_CURRENT_SOURCE_DIR}
        DEPS sh::generate sh::nn sh::eval sh::synthetic sh::datasets sh::audio sh::io sh::motion sh::core)
# One test runs the tools as a user does.
add_dependencies(test_generate socialhumanoid socialhumanoid-train-gen socialhumanoid-generate)
# The shipped generator's test loads models/demo.
target_compile_definitions(test_generate PRIVATE SH_DEMO_MODEL_DIR="${CMAKE_SOURCE_DIR}/models/demo")
