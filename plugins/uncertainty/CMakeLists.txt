semesh_add_plugin(uncertainty SOURCES uncertainty.cpp LIBRARIES TBB::tbb)
