#pragma once
// What the tests may use of the uncertainty stage's internals (semesh_plugin_testing in
// its CMakeLists): the per-voxel evidence and its scores.
#include "evidence.hpp"
