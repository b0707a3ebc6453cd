semesh_add_plugin(uncertainty SOURCES uncertainty.cpp parameters.cpp LIBRARIES TBB::tbb)
