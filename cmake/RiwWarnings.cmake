# riw_target_warnings(target): the project's own code builds warning-free with these.
function(riw_target_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
endfunction()

# riw_library(name SOURCES ... DEPS ...): a module library with public headers in include/.
function(riw_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(riw_${name} ${ARG_SOURCES})
  add_library(riw::${name} ALIAS riw_${name})
  set_target_properties(riw_${name} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME riw_${name} UNITY_BUILD ${RIW_UNITY_BUILD})
  target_include_directories(riw_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(riw_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  riw_target_warnings(riw_${name})
  install(TARGETS riw_${name} EXPORT riwslamTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()
