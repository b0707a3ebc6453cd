semesh_add_plugin(lidar_odometry SOURCES lidar_odometry.cpp point_to_plane.cpp gicp.cpp LIBRARIES ${PCL_REGISTRATION_LIBRARIES})
