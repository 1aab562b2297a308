# riw::lidar_motion: moving objects from LiDAR motion alone (no training, no LibTorch), built on
# riw::slam's ground classification, voxel clustering and range images; a segmenter plugin like
# riw::riwnet, so riw::slam keeps depending on riw::segmentation only.
file(GLOB_RECURSE RIW_LIDAR_MOTION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
riw_library(lidar_motion
  SOURCES ${RIW_LIDAR_MOTION_SOURCES}
  PUBLIC_DEPS riw::slam)
