cmake_minimum_required(VERSION 3.18)
# C is enabled because VTK (pulled in by PCL's config) needs MPI::MPI_C.
project(riwslam VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(RIW_BUILD_TESTS "Build the unit tests" ON)
option(RIW_BUILD_BENCHMARKS "Build the benchmarks" ON)
# Unity builds of the libraries and the CLI: LibTorch's 570 MB precompiled header and the
# header-only CLI11/json/spdlog are parsed once per batch instead of once per file, which takes
# the CLI's build from 7 min 22 s to 2 min 51 s on 2 cores (README "Build"). Tests stay one
# translation unit per file. OFF for quicker rebuilds of a single source file.
option(RIW_UNITY_BUILD "Unity builds of the libraries and the CLI" ON)
set(RIW_WITH_TORCH AUTO CACHE STRING "Build riw::riwnet with LibTorch: AUTO, ON or OFF")
# The CI's sanitizer job (.ci/sanitize): AddressSanitizer + UndefinedBehaviorSanitizer on every
# target, only the fast unit tests; with RIW_BUILD_FUZZERS (clang) a libFuzzer target per parser.
option(RIW_SANITIZE "Build with -fsanitize=address,undefined (fast unit tests only)" OFF)
option(RIW_BUILD_FUZZERS "Build the libFuzzer targets in tests/fuzz (needs clang)" OFF)
if(RIW_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(RIW_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "RIW_BUILD_FUZZERS needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(RiwDependencies)
include(RiwWarnings)
include(GNUInstallDirs)

add_subdirectory(core)
add_subdirectory(datasets)
add_subdirectory(segmentation)
add_subdirectory(slam)
add_subdirectory(segmentation/lidar_motion)
if(RIW_HAVE_TORCH)
  add_subdirectory(segmentation/riwnet)  # its segmenter cuts masks to the LiDAR (riw::lidar_motion)
endif()
add_subdirectory(apps)

if(RIW_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

include(RiwInstall)
