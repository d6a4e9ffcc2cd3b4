# The GMR-style SMPL-X -> robot retargeter (docs/retargeting.md).
find_package(embree 3 REQUIRED)

sh_library(NAME retarget DIR ${CMAKE_CURRENT_SOURCE_DIR}
  DEPS sh::robot sh::body sh::motion sh::io sh::core
  PRIVATE_DEPS embree)

# The default config is compiled in from config/smplx_to_g1.json (the one file to edit), so the
# library works from a clean clone, from build/bin, or installed anywhere; a --config file
# overrides it.
set(_cfg "${CMAKE_CURRENT_SOURCE_DIR}/config/smplx_to_g1.json")
set(_gen "${CMAKE_CURRENT_BINARY_DIR}/default_config.cpp")
add_custom_command(
  OUTPUT "${_gen}"
  COMMAND ${CMAKE_COMMAND} -DIN=${_cfg} -DOUT=${_gen} -P "${CMAKE_CURRENT_SOURCE_DIR}/embed_config.cmake"
  DEPENDS "${_cfg}" "${CMAKE_CURRENT_SOURCE_DIR}/embed_config.cmake"
  COMMENT "Embedding retarget config smplx_to_g1.json")
target_sources(sh_retarget PRIVATE "${_gen}")
