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

# riw_test_suite(name): one GoogleTest executable from tests/<name>/*.cpp.
function(riw_test_suite name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(test_${name} ${sources})
  target_link_libraries(test_${name} PRIVATE ${ARG_DEPS} riw_test_support GTest::gtest GTest::gtest_main GTest::gmock)
  riw_target_warnings(test_${name})
  add_dependencies(test_${name} riwslam)
  gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

riw_test_suite(core DEPS riw::core)
riw_test_suite(datasets DEPS riw::datasets)
riw_test_suite(segmentation DEPS riw::segmentation)
riw_test_suite(slam DEPS riw::slam riw::datasets)
riw_test_suite(apps DEPS riw::core riw::datasets)
if(RIW_HAVE_TORCH)
  riw_test_suite(riwnet DEPS riw::riwnet ${TORCH_LIBRARIES})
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
  if(RIW_HAVE_TORCH)
    # RIW_PIPELINE_SEGMENTER=riwnet|torchscript: the LibTorch segmenters register from riw::riwnet.
    target_link_libraries(bench_pipeline PRIVATE riw::riwnet)
    target_compile_definitions(bench_pipeline PRIVATE RIW_HAVE_RIWNET=1)
    add_executable(bench_riwnet benchmarks/riwnet/bench_riwnet.cpp)
    target_link_libraries(bench_riwnet PRIVATE riw::riwnet benchmark::benchmark)
    riw_target_warnings(bench_riwnet)
  endif()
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
