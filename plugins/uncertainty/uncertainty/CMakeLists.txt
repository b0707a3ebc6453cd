semesh_add_plugin(uncertainty SOURCES uncertainty.cpp parameters.cpp LIBRARIES TBB::tbb)
semesh_plugin_testing(uncertainty uncertainty_testing.hpp)
