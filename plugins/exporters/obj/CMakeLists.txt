semesh_add_plugin(obj SOURCES obj_exporter.cpp LIBRARIES Boost::filesystem)
