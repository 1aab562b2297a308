file(GLOB_RECURSE RIW_SLAM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
riw_library(slam
  SOURCES ${RIW_SLAM_SOURCES}
  PUBLIC_DEPS riw::core riw::segmentation Ceres::ceres ${OCTOMAP_LIBRARIES}
  PRIVATE_DEPS TBB::tbb riw_pcl)  # PCL: point-cloud file I/O, never in a public header
target_include_directories(riw_slam SYSTEM PUBLIC ${OCTOMAP_INCLUDE_DIRS})
