semesh_add_plugin(lio SOURCES lio.cpp ieskf.cpp)
