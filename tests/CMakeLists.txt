find_package(GTest REQUIRED)
include(GoogleTest)

set(RIW_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Real KITTI test data (read-only)")

add_library(riw_test_support STATIC test_support.cpp)
target_include_directories(riw_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(riw_test_support PUBLIC GTest::gtest)
target_compile_definitions(riw_test_support PUBLIC
  RIW_SHARED_DATA_DIR="${RIW_SHARED_DATA_DIR}"
  RIW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RIW_CLI_PATH="$<TARGET_FILE:riwslam>")

# Test files that need real data, the CLI or whole runs (seconds to a minute each). The others
# are the fast unit tests: labelled "fast", and the only ones the sanitizer build compiles.
set(RIW_LONG_TESTS
  core/test_data_guard.cpp
  datasets/test_kitti_mini.cpp datasets/test_synth_cli.cpp datasets/test_synth_ground_truth.cpp
  datasets/test_vkitti2_synth_fixture.cpp
  slam/test_visual_pyramid.cpp slam/test_motion_bootstrap.cpp slam/test_visual_kitti.cpp
  slam/test_lidar_registration.cpp slam/test_trajectory_metrics.cpp slam/test_visual_alignment.cpp
  slam/test_pipeline_slow_segmenter.cpp slam/test_visual_tracker.cpp slam/test_pipeline.cpp
  slam/test_lidar_kitti.cpp slam/test_lidar_synthetic.cpp slam/test_map_kitti.cpp
  lidar_motion/test_lidar_motion_kitti.cpp)

# riw_test_executable(target label sources...): one GoogleTest executable, its tests labelled.
function(riw_test_executable target label)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${target} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ${ARG_DEPS} riw_test_support GTest::gtest GTest::gtest_main GTest::gmock)
  riw_target_warnings(${target})
  if(NOT RIW_SANITIZE)
    add_dependencies(${target} riwslam)  # the CLI tests run it
  endif()
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS "${label}")
endfunction()

# riw_test_suite(name): tests/<name>/*.cpp as test_<name> (fast unit tests, label "fast") and
# test_<name>_long (the files in RIW_LONG_TESTS, label "long"); with ALL_LONG every file is in
# test_<name>, labelled "long" (the CLI and network suites).
function(riw_test_suite name)
  cmake_parse_arguments(ARG "ALL_LONG" "" "DEPS" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  set(fast "")
  set(long "")
  foreach(src ${sources})
    if(ARG_ALL_LONG OR src IN_LIST RIW_LONG_TESTS)
      list(APPEND long ${src})
    else()
      list(APPEND fast ${src})
    endif()
  endforeach()
  if(ARG_ALL_LONG)
    riw_test_executable(test_${name} long SOURCES ${long} DEPS ${ARG_DEPS})
    return()
  endif()
  if(fast)
    riw_test_executable(test_${name} fast SOURCES ${fast} DEPS ${ARG_DEPS})
  endif()
  if(long AND NOT RIW_SANITIZE)
    riw_test_executable(test_${name}_long long SOURCES ${long} DEPS ${ARG_DEPS})
  endif()
endfunction()

riw_test_suite(core DEPS riw::core)
riw_test_suite(datasets DEPS riw::datasets)
riw_test_suite(segmentation DEPS riw::segmentation)
riw_test_suite(slam DEPS riw::slam riw::datasets riw_pcl)  # PCL writes the files the readers are tested on
riw_test_suite(lidar_motion DEPS riw::lidar_motion riw::datasets)
if(NOT RIW_SANITIZE)
  riw_test_suite(apps ALL_LONG DEPS riw::core riw::datasets)
  if(RIW_HAVE_TORCH)
    riw_test_suite(riwnet ALL_LONG DEPS riw::riwnet ${TORCH_LIBRARIES})
  endif()
endif()
if(RIW_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# Benchmarks (Google Benchmark): tests/benchmarks/bench_<name>.cpp, one executable each.
# They are not run by ctest; run e.g. ./build/tests/bench_synth and quote the figures.
if(RIW_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/benchmarks/bench_*.cpp)
  foreach(src ${bench_sources})
    get_filename_component(bench ${src} NAME_WE)
    add_executable(${bench} ${src})
    target_link_libraries(${bench} PRIVATE riw::core riw::datasets riw::segmentation riw::slam riw_test_support benchmark::benchmark)
    riw_target_warnings(${bench})
  endforeach()
  # The hand-written k-d tree, voxel filter and clustering against PCL's and nanoflann's.
  target_link_libraries(bench_spatial PRIVATE riw_pcl)
  target_link_libraries(bench_lidar_motion PRIVATE riw::lidar_motion)
  if(RIW_HAVE_TORCH)
    # RIW_PIPELINE_SEGMENTER=riwnet|torchscript: the LibTorch segmenters register from riw::riwnet.
    target_link_libraries(bench_pipeline PRIVATE riw::riwnet)
    target_compile_definitions(bench_pipeline PRIVATE RIW_HAVE_RIWNET=1)
    add_executable(bench_riwnet benchmarks/riwnet/bench_riwnet.cpp)
    target_link_libraries(bench_riwnet PRIVATE riw::riwnet benchmark::benchmark)
    riw_target_warnings(bench_riwnet)
  endif()
endif()

if(RIW_SANITIZE)
  return()  # the sanitizer build runs only the fast unit tests and the fuzzers
endif()

# Install test: `cmake --install` this build into a fresh prefix, then configure, build and run a
# tiny consumer project (tests/install_consumer) that does find_package(riwslam) and links riw::slam.
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/install_consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_consumer_test
    -DGENERATOR=${CMAKE_GENERATOR}
    -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
    -DC_COMPILER=${CMAKE_C_COMPILER}
    -DCONFIG=$<CONFIG>
    "-DEXTRA_PREFIX_PATH=${CMAKE_PREFIX_PATH}"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer/run_install_test.cmake)
set_tests_properties(install_consumer PROPERTIES TIMEOUT 600 LABELS install)
