semesh_add_plugin(label_image SOURCES label_image.cpp LIBRARIES opencv_core)
