# Evaluation behind `semesh eval`: trajectories (and, later, meshes and labels).
add_library(semesh_eval STATIC trajectory_metrics.cpp label_metrics.cpp mesh_metrics.cpp surface_distance.cpp icp_refine.cpp uncertainty_metrics.cpp)
target_include_directories(semesh_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(semesh_eval PUBLIC semesh ${PCL_IO_LIBRARIES} ${PCL_KDTREE_LIBRARIES} ${PCL_SEARCH_LIBRARIES} ${PCL_REGISTRATION_LIBRARIES} TBB::tbb
  lz4)  # Debian's FLANN (under PCL's k-d tree) uses LZ4 without linking it
semesh_set_warnings(semesh_eval)
