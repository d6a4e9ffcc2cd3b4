# The synthetic co-speech corpus generator (espeak-ng speech, stand-in body motion, BEAT2 layout).
sh_library(NAME synthetic DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS sh::datasets sh::speech sh::audio sh::body sh::motion sh::io sh::core)
