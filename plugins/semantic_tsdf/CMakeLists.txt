semesh_add_plugin(semantic_tsdf SOURCES semantic_tsdf.cpp parameters.cpp LIBRARIES TBB::tbb)
