# The live window is a library of its own so that the rendering tests drive the same code
# the plugin runs (through vtk_viewer_testing.hpp).
add_library(semesh_vtk_viewer_live STATIC live_viewer.cpp)
target_link_libraries(semesh_vtk_viewer_live PUBLIC semesh semesh_view opencv_imgproc)
set_target_properties(semesh_vtk_viewer_live PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
semesh_set_warnings(semesh_vtk_viewer_live)
semesh_add_plugin(vtk_viewer SOURCES vtk_viewer.cpp LIBRARIES semesh_vtk_viewer_live)
vtk_module_autoinit(TARGETS semesh_plugin_vtk_viewer MODULES ${VTK_LIBRARIES})
semesh_plugin_testing(vtk_viewer vtk_viewer_testing.hpp)
target_link_libraries(semesh_plugin_vtk_viewer_testing INTERFACE semesh_vtk_viewer_live)
