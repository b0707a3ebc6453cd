# The rendering shared by `semesh view`, the live `vtk_viewer` observer and the pictures
# of `eval mesh` / `ablate`: VTK's OpenGL rendering (Debian's VTK 9.1, also under PCL).
find_package(VTK 9 REQUIRED COMPONENTS CommonCore CommonDataModel FiltersCore IOImage IOGeometry RenderingCore
  RenderingOpenGL2 RenderingFreeType RenderingAnnotation InteractionStyle)
find_package(X11 REQUIRED)
add_library(semesh_view STATIC src/view_data.cpp src/colouring.cpp src/vtk_scene.cpp src/display.cpp src/panel_window.cpp)
target_include_directories(semesh_view PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(semesh_view PUBLIC semesh ${VTK_LIBRARIES} ${PCL_IO_LIBRARIES} PRIVATE X11::X11)
# VTK's object factories (the OpenGL render window, the FreeType text renderer) register
# through this; without it a render window is an abstract class at run time.
vtk_module_autoinit(TARGETS semesh_view MODULES ${VTK_LIBRARIES})
semesh_set_warnings(semesh_view)
