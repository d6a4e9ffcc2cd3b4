sh_test(NAME sim DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS sh::sim sh::robot sh::core)
