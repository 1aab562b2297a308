file(GLOB_RECURSE RIW_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
riw_library(core
  SOURCES ${RIW_CORE_SOURCES}
  PUBLIC_DEPS Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs ${RIW_YAML_TARGET} spdlog::spdlog nlohmann_json::nlohmann_json Threads::Threads)
