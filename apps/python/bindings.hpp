#pragma once
// What the files of the Python module share: each adds its part of the module.
#include <string>

#include <nlohmann/json.hpp>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "semesh/host/plugin_registry.hpp"
#include "semesh/mesh.hpp"

namespace semesh::py {

namespace pyb = pybind11;

void addRun(pyb::module_& m);   // semesh.run, RunResult
void addMap(pyb::module_& m);   // semesh.Map
void addEval(pyb::module_& m);  // semesh._eval_mesh, _eval_traj, _eval_panoptic (wrapped by semesh.eval)
void addMeshIo(pyb::module_& m);  // semesh._write_mesh_ply, _read_mesh_ply (wrapped by semesh.Mesh)

/// The plugins, found once per process on the same path as the command line's.
const PluginRegistry& registry();

/// JSON to Python objects (dict, list, float, ...), and Python to JSON (dicts of stage
/// parameters; anything json.dumps takes).
pyb::object toPython(const nlohmann::json& j);
nlohmann::json fromPython(const pyb::handle& o);

/// A mesh as a dict of NumPy arrays: vertices (N x 3 float64), normals (N x 3 float32),
/// faces (M x 3 int32), per-vertex labels, instances, s_sem, s_geom, per-face face_labels,
/// face_instances. The faces' buffer is taken over from `mesh`, not copied.
pyb::dict meshArrays(SemanticMesh&& mesh);

}  // namespace semesh::py
