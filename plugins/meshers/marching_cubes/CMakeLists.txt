# VTK for its marching-cubes case table; meshoptimizer for the optional decimation.
find_library(MESHOPTIMIZER_LIBRARY meshoptimizer REQUIRED)
semesh_add_plugin(marching_cubes SOURCES marching_cubes.cpp block_mesher.cpp level_mesher.cpp mesh_assembly.cpp
  LIBRARIES VTK::CommonDataModel TBB::tbb ${MESHOPTIMIZER_LIBRARY})
