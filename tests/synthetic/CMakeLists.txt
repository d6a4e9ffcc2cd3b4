sh_test(NAME synthetic DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS sh::synthetic sh::eval sh::datasets sh::speech sh::audio sh::body sh::motion sh::io sh::core)
# One test runs the tool as a user does.
add_dependencies(test_synthetic socialhumanoid-data)
