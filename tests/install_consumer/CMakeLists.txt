# A tiny downstream project: finds the installed riwslam package and links riw::slam.
cmake_minimum_required(VERSION 3.18)
project(riw_install_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(riwslam 0.1 REQUIRED)

add_executable(riw_consumer main.cpp)
target_link_libraries(riw_consumer PRIVATE riw::slam riw::datasets)
