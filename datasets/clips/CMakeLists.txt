# Clip and window datasets over BEAT2-layout folders (BEAT2, the synthetic corpus); torch-free.
sh_library(NAME clips DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS sh::datasets sh::motion sh::io sh::core)
find_package(Threads REQUIRED)
target_link_libraries(sh_clips PRIVATE Threads::Threads)
