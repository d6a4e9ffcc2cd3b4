sh_test(NAME mocap DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS sh::mocap sh::body sh::io sh::datasets PkgConfig::SNDFILE)
# The end-to-end test runs a fitted capture through the tools a user would: fit, data check,
# retarget, render.
add_dependencies(test_mocap socialhumanoid-mocap socialhumanoid-data)
foreach(_tool retarget render)
  if(TARGET socialhumanoid-${_tool})
    add_dependencies(test_mocap socialhumanoid-${_tool})
  endif()
endforeach()
# Layout files shipped as examples (docs/layouts) are read from the source tree.
target_compile_definitions(test_mocap PRIVATE SH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
