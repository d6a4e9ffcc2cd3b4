sh_library(NAME body DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS sh::core sh::motion sh::io)
