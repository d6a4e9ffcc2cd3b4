sh_library(NAME datasets DIR ${CMAKE_CURRENT_SOURCE_DIR}/beat2 DEPS sh::core sh::motion sh::io)
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/synthetic/CMakeLists.txt")
  add_subdirectory(synthetic)
endif()
