sh_test(NAME clips DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS sh::clips sh::datasets sh::motion sh::io sh::core)
