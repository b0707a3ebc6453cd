# Finds Debian's librosbag-storage-dev without its CMake package.
#
# find_package(rosbag_storage) goes through ament_cmake and pluginlib, which run python3
# and need python3-ament-package (a pyenv python3 on PATH breaks it), and the .pc file
# requires a pluginlib.pc Debian does not ship. So: headers and libraries by hand.
# Defines the imported target RosbagStorage::RosbagStorage.
find_path(ROSBAG_INCLUDE_DIR rosbag/bag.h)
find_path(SENSOR_MSGS_INCLUDE_DIR sensor_msgs/PointCloud2.h)
find_path(PLUGINLIB_INCLUDE_DIR pluginlib/class_loader.hpp PATH_SUFFIXES pluginlib)
find_path(CLASS_LOADER_INCLUDE_DIR class_loader/class_loader.hpp PATH_SUFFIXES class_loader)
find_path(RCPPUTILS_INCLUDE_DIR rcpputils/shared_library.hpp PATH_SUFFIXES rcpputils)
find_path(RCUTILS_INCLUDE_DIR rcutils/types.h PATH_SUFFIXES rcutils)
find_path(AMENT_INDEX_INCLUDE_DIR ament_index_cpp/get_package_prefix.hpp PATH_SUFFIXES ament_index_cpp)
find_library(ROSBAG_STORAGE_LIBRARY rosbag_storage)
find_library(ROSTIME_LIBRARY rostime)
find_library(ROSCPP_SERIALIZATION_LIBRARY roscpp_serialization)
find_library(CPP_COMMON_LIBRARY cpp_common)
find_library(CONSOLE_BRIDGE_LIBRARY console_bridge)

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(RosbagStorage DEFAULT_MSG
  ROSBAG_INCLUDE_DIR SENSOR_MSGS_INCLUDE_DIR PLUGINLIB_INCLUDE_DIR CLASS_LOADER_INCLUDE_DIR
  RCPPUTILS_INCLUDE_DIR RCUTILS_INCLUDE_DIR AMENT_INDEX_INCLUDE_DIR ROSBAG_STORAGE_LIBRARY ROSTIME_LIBRARY
  ROSCPP_SERIALIZATION_LIBRARY CPP_COMMON_LIBRARY CONSOLE_BRIDGE_LIBRARY)

if(RosbagStorage_FOUND AND NOT TARGET RosbagStorage::RosbagStorage)
  add_library(RosbagStorage::RosbagStorage INTERFACE IMPORTED)
  set_target_properties(RosbagStorage::RosbagStorage PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${ROSBAG_INCLUDE_DIR};${SENSOR_MSGS_INCLUDE_DIR};${PLUGINLIB_INCLUDE_DIR};${CLASS_LOADER_INCLUDE_DIR};${RCPPUTILS_INCLUDE_DIR};${RCUTILS_INCLUDE_DIR};${AMENT_INDEX_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "${ROSBAG_STORAGE_LIBRARY};${ROSTIME_LIBRARY};${ROSCPP_SERIALIZATION_LIBRARY};${CPP_COMMON_LIBRARY};${CONSOLE_BRIDGE_LIBRARY}")
endif()
