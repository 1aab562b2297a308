include(CMakePackageConfigHelpers)
install(TARGETS riw_pcl EXPORT riwslamTargets)
install(EXPORT riwslamTargets NAMESPACE riw:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/riwslam)
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/riwslamConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/riwslamConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/riwslam)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/riwslamConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/riwslamConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/riwslamConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/riwslam)
