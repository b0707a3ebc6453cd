# The Python module `semesh` (docs/python.md): pybind11 bindings of the pipeline, the map
# and the evaluations, built against Debian's python3 with Debian's pybind11-dev. Like the
# command line it is a top layer: it may use every library, nothing uses it.
# Debian's interpreter, not one a version manager puts first on PATH (a module built for
# another Python does not import into Debian's); -DPython3_EXECUTABLE=... picks another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 CONFIG REQUIRED)
set(SEMESH_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} CACHE INTERNAL "the interpreter the module is built for (its tests run with it)")

pybind11_add_module(semesh_python MODULE
  module.cpp
  py_arrays.cpp
  py_run.cpp
  py_map.cpp
  py_eval.cpp
)
# The package folder build/python/semesh/: the compiled part (_semesh) beside __init__.py,
# so that PYTHONPATH=build/python imports it from the build tree.
set(SEMESH_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/semesh)
set_target_properties(semesh_python PROPERTIES OUTPUT_NAME _semesh LIBRARY_OUTPUT_DIRECTORY ${SEMESH_PYTHON_DIR})
target_link_libraries(semesh_python PRIVATE semesh semesh_eval)
semesh_set_warnings(semesh_python)
foreach(f __init__.py eval.py)
  configure_file(semesh/${f} ${SEMESH_PYTHON_DIR}/${f} COPYONLY)
endforeach()

# Installed into the prefix's Python path (Debian's python3 reads
# <prefix>/lib/python3.X/dist-packages), finding libsemesh three folders up, in <prefix>/lib.
set(SEMESH_PYTHON_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages/semesh
    CACHE STRING "where cmake --install puts the Python package, relative to the prefix")
set_target_properties(semesh_python PROPERTIES INSTALL_RPATH "$ORIGIN/../../..")
install(TARGETS semesh_python LIBRARY DESTINATION ${SEMESH_PYTHON_INSTALL_DIR})
install(FILES semesh/__init__.py semesh/eval.py DESTINATION ${SEMESH_PYTHON_INSTALL_DIR})
target_compile_definitions(semesh_python PRIVATE SEMESH_VERSION_STRING="${PROJECT_VERSION}")
