semesh_add_plugin(ply SOURCES ply_exporter.cpp)
