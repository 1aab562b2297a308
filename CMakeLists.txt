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
set(RIW_WITH_TORCH AUTO CACHE STRING "Build riw::riwnet with LibTorch: AUTO, ON or OFF")

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(RiwDependencies)
include(RiwWarnings)
include(GNUInstallDirs)

add_subdirectory(core)
add_subdirectory(datasets)
add_subdirectory(segmentation)
if(RIW_HAVE_TORCH)
  add_subdirectory(segmentation/riwnet)
endif()
add_subdirectory(slam)
add_subdirectory(apps)

if(RIW_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

include(RiwInstall)
