# One libFuzzer target per parser: tests/fuzz/fuzz_<name>.cpp, seeds in corpus/<name>/.
# Run one: ./build-asan/tests/fuzz/fuzz_pcd -max_total_time=20 NEW_DIR tests/fuzz/corpus/pcd
file(GLOB fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
add_custom_target(fuzzers)
foreach(src ${fuzz_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE riw::core riw::datasets riw::slam)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  riw_target_warnings(${name})
  add_dependencies(fuzzers ${name})
endforeach()
