semesh_add_plugin(folder SOURCES folder_source.cpp LIBRARIES ${PCL_IO_LIBRARIES} opencv_core)
