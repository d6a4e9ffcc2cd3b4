find_package(assimp REQUIRED)
sh_test(NAME render DIR ${CMAKE_CURRENT_SOURCE_DIR}
        DEPS sh::render sh::retarget sh::robot sh::datasets sh::body sh::io sh::motion sh::core assimp::assimp)
# The tool tests run the built executable.
if(TARGET socialhumanoid-render)
  add_dependencies(test_render socialhumanoid-render)
endif()
