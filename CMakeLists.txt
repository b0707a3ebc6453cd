cmake_minimum_required(VERSION 3.20)
# C is enabled as well as CXX because Debian's VTK 9.1 package config (pulled in by
# PCL) asks for MPI's C target; without C, find_package(PCL) fails on VTK::mpi.
project(semesh VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SEMESH_BUILD_TESTS "Build the GoogleTest suites" ON)
option(SEMESH_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(SEMESH_FUZZ "Build the libFuzzer targets (clang; see scripts/fuzz.sh)" OFF)

include(GNUInstallDirs)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

if(SEMESH_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SEMESH_FUZZ needs clang (CXX=clang++): libFuzzer is part of clang")
  endif()
  # Coverage for libFuzzer everywhere, the sanitizers that turn bugs into findings.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SEMESH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Build-tree layout mirrors the install layout (lib/, lib/semesh/plugins, bin/) so that
# the plugin loader finds plugins relative to libsemesh in both places with one rule.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR})
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR})
set(SEMESH_PLUGIN_SUBDIR ${CMAKE_INSTALL_LIBDIR}/semesh/plugins)
set(SEMESH_PLUGIN_BUILD_DIR ${CMAKE_BINARY_DIR}/${SEMESH_PLUGIN_SUBDIR})
set(CMAKE_BUILD_RPATH ${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR})
# Relocatable installs: the binary finds libsemesh relative to itself.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED COMPONENTS filesystem)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d dnn)
# libpng and libjpeg-turbo decode the images a run reads (semesh/util/image_codec.hpp).
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)  # the .usdz CRC (zlib comes with libpng-dev)
find_package(JPEG REQUIRED)
# libdeflate inflates the PNG masks (framework/src/util/png_direct.cpp); Debian ships only its .pc.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
find_package(PCL 1.13 REQUIRED COMPONENTS common io kdtree search registration)
find_package(TBB REQUIRED)
# VTK: the marching-cubes case table (and the viewer); PCL pulls VTK in too.
find_package(VTK 9 REQUIRED COMPONENTS CommonDataModel)
find_package(Threads REQUIRED)
find_package(RosbagStorage REQUIRED)
find_package(embree 3 REQUIRED)

include(SemeshWarnings)
include(SemeshPlugin)

# Layers, each using only those above it (docs/architecture.md): the framework (plugin
# contract + host), the libraries, the plugins, then the programs.
add_subdirectory(framework)
add_subdirectory(libs/io_rosbag)
add_subdirectory(libs/sim)
add_subdirectory(libs/eval)
add_subdirectory(libs/viewer)
add_subdirectory(plugins)
add_subdirectory(bench)
add_subdirectory(apps/semesh)
add_subdirectory(apps/python)
add_subdirectory(fuzz)

if(SEMESH_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# Exported CMake package: find_package(semesh) gives semesh::semesh and semesh_add_plugin().
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/semeshConfig.cmake.in
  ${CMAKE_BINARY_DIR}/semeshConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/semesh)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/semeshConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/semeshConfig.cmake ${CMAKE_BINARY_DIR}/semeshConfigVersion.cmake
  cmake/SemeshPlugin.cmake cmake/SemeshWarnings.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/semesh)
install(EXPORT semeshTargets NAMESPACE semesh:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/semesh)
# Configs and the models they name, side by side as in the source tree, so that a config's
# relative paths (../models/...) hold in the install too.
install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/semesh/configs)
install(DIRECTORY models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/semesh/models)
