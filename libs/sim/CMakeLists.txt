# The recording simulator behind `semesh sim` (Embree ray casting, ROS1 bag output).
add_library(semesh_sim STATIC src/scene.cpp src/raycaster.cpp src/trajectory.cpp src/lidar_imu.cpp src/camera.cpp src/recording_writer.cpp src/observed_surface.cpp src/simulator.cpp)
target_include_directories(semesh_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(semesh_sim PUBLIC semesh semesh_rosbag_io embree TBB::tbb opencv_calib3d opencv_imgproc opencv_imgcodecs)
semesh_set_warnings(semesh_sim)
