sh_test(NAME speech DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS sh::speech sh::audio sh::io sh::core)
