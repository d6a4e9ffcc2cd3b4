# Helpers that keep every library, tool and test declared the same way.

# sh_library(NAME <name> DIR <dir> [DEPS <targets>...] [PRIVATE_DEPS <targets>...])
# A static library from <dir>/src/*.cpp with public headers in <dir>/include (sh/<name>/...).
function(sh_library)
  cmake_parse_arguments(A "" "NAME;DIR" "DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB _src CONFIGURE_DEPENDS "${A_DIR}/src/*.cpp")
  add_library(sh_${A_NAME} STATIC ${_src})
  add_library(sh::${A_NAME} ALIAS sh_${A_NAME})
  target_include_directories(sh_${A_NAME} PUBLIC "${A_DIR}/include")
  target_link_libraries(sh_${A_NAME} PUBLIC ${A_DEPS} PRIVATE ${A_PRIVATE_DEPS})
endfunction()

# sh_tool(JOB <job> SOURCES <files>... DEPS <targets>...)
# The executable build/bin/socialhumanoid-<job>, run by the front door as `socialhumanoid <job>`.
function(sh_tool)
  cmake_parse_arguments(A "" "JOB" "SOURCES;DEPS" ${ARGN})
  foreach(_s ${A_SOURCES})
    if(NOT IS_ABSOLUTE "${_s}")
      set(_s "${CMAKE_CURRENT_SOURCE_DIR}/${_s}")
    endif()
    if(NOT EXISTS "${_s}")
      message(WARNING "socialhumanoid-${A_JOB}: ${_s} not written yet, tool not built")
      return()
    endif()
  endforeach()
  add_executable(socialhumanoid-${A_JOB} ${A_SOURCES})
  target_link_libraries(socialhumanoid-${A_JOB} PRIVATE ${A_DEPS})
endfunction()

# sh_test(NAME <name> DIR <dir> DEPS <targets>...)
# One GoogleTest executable from <dir>/*.cpp, its tests discovered by ctest.
function(sh_test)
  cmake_parse_arguments(A "" "NAME;DIR" "DEPS" ${ARGN})
  file(GLOB _src CONFIGURE_DEPENDS "${A_DIR}/*.cpp")
  if(NOT _src)
    message(WARNING "tests/${A_NAME}: no test sources yet, test_${A_NAME} not built")
    return()
  endif()
  add_executable(test_${A_NAME} ${_src})
  target_link_libraries(test_${A_NAME} PRIVATE ${A_DEPS} sh::testing GTest::gtest GTest::gtest_main)
  set_target_properties(test_${A_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests")
  gtest_discover_tests(test_${A_NAME}
    # Two variables: a second ENVIRONMENT entry would be split at its ';' by gtest_discover_tests.
    PROPERTIES ENVIRONMENT "SH_SHARED_DIR=${SH_SHARED_DIR}"
               ENVIRONMENT_MODIFICATION "SH_BIN_DIR=set:${CMAKE_BINARY_DIR}/bin"
    DISCOVERY_TIMEOUT 60)
endfunction()
