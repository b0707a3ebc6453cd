# Evaluation behind `semesh eval`: trajectories (and, later, meshes and labels).
add_library(semesh_eval STATIC src/trajectory_metrics.cpp src/label_metrics.cpp src/mesh_metrics.cpp src/surface_distance.cpp src/icp_refine.cpp src/uncertainty_metrics.cpp src/panoptic_metrics.cpp)
target_include_directories(semesh_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(semesh_eval PUBLIC semesh ${PCL_IO_LIBRARIES} ${PCL_KDTREE_LIBRARIES} ${PCL_SEARCH_LIBRARIES} ${PCL_REGISTRATION_LIBRARIES} TBB::tbb
  lz4)  # Debian's FLANN (under PCL's k-d tree) uses LZ4 without linking it
semesh_set_warnings(semesh_eval)
