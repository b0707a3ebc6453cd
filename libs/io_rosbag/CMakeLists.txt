# ROS1 bag reading and writing shared by the rosbag source plugin and the simulator.
# The image decoder needs no ROS types, so tests and fuzzers use it on raw
# bytes (PointCloud2 layouts are decoded by the framework: semesh/point_fields.hpp);
# bag_messages adapts Debian's sensor_msgs to them.
add_library(semesh_rosbag_io STATIC src/image.cpp src/bag_messages.cpp src/bag_summary.cpp)
target_include_directories(semesh_rosbag_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(semesh_rosbag_io PUBLIC semesh RosbagStorage::RosbagStorage opencv_imgproc)
semesh_set_warnings(semesh_rosbag_io)
