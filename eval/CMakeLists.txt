# Evaluation behind `semesh eval`: trajectories (and, later, meshes and labels).
add_library(semesh_eval STATIC trajectory_metrics.cpp label_metrics.cpp)
target_include_directories(semesh_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(semesh_eval PUBLIC semesh ${PCL_IO_LIBRARIES})
semesh_set_warnings(semesh_eval)
