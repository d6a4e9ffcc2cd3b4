sh_test(NAME mocap DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS sh::mocap sh::body sh::io sh::datasets)
