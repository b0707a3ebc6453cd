semesh_add_plugin(semantic_tsdf SOURCES semantic_tsdf.cpp parameters.cpp reference_integration.cpp fine_level.cpp fine_rays.cpp refined_blocks_by_direction.cpp memory_budget.cpp LIBRARIES TBB::tbb)
semesh_plugin_testing(semantic_tsdf semantic_tsdf_testing.hpp)
