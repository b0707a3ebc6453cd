# An out-of-tree semesh plugin: built against an installed semesh with find_package.
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<semesh install prefix>
#   cmake --build build
#   SEMESH_PLUGIN_PATH=$PWD/build semesh plugins scan_stats_csv
cmake_minimum_required(VERSION 3.20)
project(semesh_example_plugin LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(semesh 0.1 REQUIRED)

# semesh_add_plugin comes with the semesh package.
semesh_add_plugin(scan_stats_csv SOURCES src/scan_stats_csv.cpp)
