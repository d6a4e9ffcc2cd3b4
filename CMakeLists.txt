cmake_minimum_required(VERSION 3.25)
project(SocialHumanoid VERSION 0.1.0 LANGUAGES C CXX)

# Release by default: the toolkit's numbers (speeds in benchmarks and reports) mean nothing in Debug.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SH_NATIVE "Tune for this machine's CPU (-march=native); every machine builds its own binaries" ON)
option(SH_BUILD_TESTS "Build the tests" ON)
option(SH_BUILD_BENCHMARKS "Build the benchmarks" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# gold links libtorch's 287 libraries in 0.15 s instead of 1 s (stack-feasibility.md 1.5).
include(CheckLinkerFlag)
check_linker_flag(CXX "-fuse-ld=gold" SH_HAVE_GOLD)
if(SH_HAVE_GOLD)
  add_link_options("-fuse-ld=gold")
endif()

add_compile_options(-Wall -Wextra -Wpedantic -Wno-unused-parameter)
if(SH_NATIVE)
  add_compile_options(-march=native)
  # GCC 12 warns from inside its own AVX-512 intrinsics when it inlines Eigen's fixed-size
  # kernels (gcc bug 105593 family): "__Y may be used uninitialized", "__m512d_u partly outside
  # array bounds". They are in <avx512fintrin.h>, not in our code, and drown real warnings.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    add_compile_options(-Wno-maybe-uninitialized -Wno-array-bounds)
  endif()
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")

# The folder of shared test data (../shared beside the project); tests skip when it is absent.
get_filename_component(SH_SHARED_DIR_DEFAULT "${CMAKE_SOURCE_DIR}/../shared" ABSOLUTE)
set(SH_SHARED_DIR "${SH_SHARED_DIR_DEFAULT}" CACHE PATH "Shared data folder (tests and demo)")

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(ZLIB REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
pkg_check_modules(SOXR REQUIRED IMPORTED_TARGET soxr)
pkg_check_modules(FFTW REQUIRED IMPORTED_TARGET fftw3)
find_package(OpenMP REQUIRED)
# libtorch once, here: its imported targets are visible only below the folder that finds it, and
# lib/nn, its tools and tests live in different folders. (Only the targets that link it pay.)
find_package(Torch REQUIRED)

include(cmake/SocialHumanoid.cmake)

if(SH_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(SH_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

add_subdirectory(lib/core)
add_subdirectory(lib/motion)
add_subdirectory(lib/io)
add_subdirectory(lib/audio)
add_subdirectory(lib/body)
# Libraries still being written join the build when their folder has a CMakeLists.txt.
foreach(_lib mocap speech robot retarget nn generate sim control deploy render live)
  if(EXISTS "${CMAKE_SOURCE_DIR}/lib/${_lib}/CMakeLists.txt")
    add_subdirectory(lib/${_lib})
  endif()
endforeach()
add_subdirectory(datasets)
add_subdirectory(eval)
add_subdirectory(tools)
if(SH_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(SH_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
