semesh_add_plugin(vtk_viewer SOURCES vtk_viewer.cpp live_viewer.cpp LIBRARIES semesh_view opencv_imgproc)
target_include_directories(semesh_plugin_vtk_viewer PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
vtk_module_autoinit(TARGETS semesh_plugin_vtk_viewer MODULES ${VTK_LIBRARIES})
