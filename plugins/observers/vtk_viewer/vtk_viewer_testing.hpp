#pragma once
// What the tests may use of vtk_viewer's internals (semesh_plugin_testing in its
// CMakeLists): the live window, driven without a pipeline.
#include "live_viewer.hpp"
