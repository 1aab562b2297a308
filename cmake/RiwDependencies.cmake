# Every third-party package the build uses; all come from Debian 12 (cmake/install_deps.sh).
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Ceres REQUIRED)
find_package(octomap REQUIRED)
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
# PCL's config pulls VTK, which we never use; asking only for these components avoids it.
set(CMAKE_DISABLE_FIND_PACKAGE_VTK ON)
find_package(PCL 1.12 REQUIRED COMPONENTS common kdtree search filters segmentation)
unset(CMAKE_DISABLE_FIND_PACKAGE_VTK)

# yaml-cpp 0.7 on Debian exports the plain target name.
if(TARGET yaml-cpp::yaml-cpp)
  set(RIW_YAML_TARGET yaml-cpp::yaml-cpp)
else()
  set(RIW_YAML_TARGET yaml-cpp)
endif()

# PCL exposes variables, not imported targets with usage requirements: wrap them once.
if(NOT TARGET riw_pcl)
  add_library(riw_pcl INTERFACE)
  target_include_directories(riw_pcl SYSTEM INTERFACE ${PCL_INCLUDE_DIRS})
  target_link_libraries(riw_pcl INTERFACE ${PCL_LIBRARIES})
  target_compile_definitions(riw_pcl INTERFACE ${PCL_DEFINITIONS})
endif()

if(RIW_WITH_TORCH)
  find_package(Torch REQUIRED)
endif()
