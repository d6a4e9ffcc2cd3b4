sh_test(NAME retarget DIR ${CMAKE_CURRENT_SOURCE_DIR}
        DEPS sh::retarget sh::robot sh::datasets sh::body sh::io sh::motion sh::core)
# The tool tests run the built executable.
if(TARGET socialhumanoid-retarget)
  add_dependencies(test_retarget socialhumanoid-retarget)
endif()
# The retargeter against the controller (standing pose == default_q): links lib/control, so
# kept out of test_retarget.
if(TARGET sh_control)
  sh_test(NAME retarget_controller DIR ${CMAKE_CURRENT_SOURCE_DIR}/controller
          DEPS sh::retarget sh::control sh::robot sh::body sh::motion sh::core)
endif()
