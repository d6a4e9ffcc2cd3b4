sh_test(NAME retarget DIR ${CMAKE_CURRENT_SOURCE_DIR}
        DEPS sh::retarget sh::robot sh::datasets sh::body sh::io sh::motion sh::core)
# The tool tests run the built executable.
if(TARGET socialhumanoid-retarget)
  add_dependencies(test_retarget socialhumanoid-retarget)
endif()
