# ctest driver: installs the current build into a fresh prefix, then configures, builds and runs
# the consumer project against it. Variables: BUILD_DIR, SOURCE_DIR, WORK_DIR, GENERATOR,
# CXX_COMPILER, C_COMPILER, CONFIG (multi-config generators) and EXTRA_PREFIX_PATH (where the
# dependencies were found, e.g. LibTorch).
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")

function(run_step name)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "install test: ${name} failed (${rc})\n${out}\n${err}")
  endif()
  set(STEP_OUTPUT "${out}" PARENT_SCOPE)
endfunction()

set(config_args)
if(CONFIG)
  set(config_args --config ${CONFIG})
endif()
run_step("cmake --install" ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${WORK_DIR}/prefix" ${config_args})
foreach(f include/riw/core/se3.hpp include/riw/slam/version.hpp lib/cmake/riwslam/riwslamConfig.cmake
          lib/cmake/riwslam/riwslamConfigVersion.cmake lib/cmake/riwslam/riwslamTargets.cmake)
  if(NOT EXISTS "${WORK_DIR}/prefix/${f}")
    message(FATAL_ERROR "install test: ${f} was not installed")
  endif()
endforeach()

run_step("configure consumer" ${CMAKE_COMMAND} -S "${SOURCE_DIR}" -B "${WORK_DIR}/build" -G "${GENERATOR}"
         -DCMAKE_BUILD_TYPE=Release "-DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix;${EXTRA_PREFIX_PATH}"
         -DCMAKE_CXX_COMPILER=${CXX_COMPILER} -DCMAKE_C_COMPILER=${C_COMPILER})
run_step("build consumer" ${CMAKE_COMMAND} --build "${WORK_DIR}/build" ${config_args})
find_program(consumer riw_consumer PATHS "${WORK_DIR}/build" "${WORK_DIR}/build/${CONFIG}" NO_DEFAULT_PATH REQUIRED)
run_step("run consumer" "${consumer}")
message(STATUS "${STEP_OUTPUT}")
if(NOT STEP_OUTPUT MATCHES "riwslam [0-9]+\\.[0-9]+\\.[0-9]+: SE3 exp/log round trip ok")
  message(FATAL_ERROR "install test: unexpected consumer output: ${STEP_OUTPUT}")
endif()
file(REMOVE_RECURSE "${WORK_DIR}")
