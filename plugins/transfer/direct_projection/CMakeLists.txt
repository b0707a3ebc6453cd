semesh_add_plugin(direct_projection SOURCES direct_projection.cpp LIBRARIES ${PCL_IO_LIBRARIES})
