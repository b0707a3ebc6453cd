// The compiled part of the Python package `semesh` (semesh/_semesh.so); semesh/__init__.py
// re-exports it with the pure-Python parts (Mesh, eval).
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "semesh/errors.hpp"
#include "semesh/params.hpp"
#include "semesh/stages.hpp"

namespace semesh::py {

const PluginRegistry& registry() {
  static const PluginRegistry r;
  return r;
}

namespace {

/// Every plugin by stage: name, stage key, summary, file and parameters (as `semesh plugins NAME` lists them).
pyb::list plugins() {
  pyb::list out;
  for (const PluginInfo* p : registry().all()) {
    pyb::list params;
    for (const ParamSpec& s : p->schema) {
      pyb::dict d;
      d["key"] = s.key;
      d["type"] = toString(s.type);
      d["default"] = s.default_yaml;
      d["required"] = s.required;
      d["doc"] = s.doc;
      if (s.min) d["min"] = *s.min;
      if (s.max) d["max"] = *s.max;
      if (!s.choices.empty()) d["choices"] = s.choices;
      params.append(d);
    }
    pyb::dict d;
    d["name"] = p->name;
    d["stage"] = stageKey(p->kind);
    d["summary"] = p->summary;
    d["file"] = p->file;
    d["params"] = params;
    d["usable"] = p->descriptor != nullptr;
    if (!p->rejected_because.empty()) d["rejected_because"] = p->rejected_because;
    out.append(d);
  }
  return out;
}

}  // namespace

}  // namespace semesh::py

PYBIND11_MODULE(_semesh, m) {
  namespace py = semesh::py;
  m.doc() = "semesh: LiDAR + IMU + RGB recordings to semantically labelled meshes (see docs/python.md)";
  // The command line's error kinds, with its messages: a bad pipeline, calibration or
  // parameter (file, line and key named), and bad input data (the file named).
  static pybind11::exception<semesh::Error> error(m, "Error", PyExc_RuntimeError);
  static pybind11::exception<semesh::ConfigError> config_error(m, "ConfigError", error.ptr());
  static pybind11::exception<semesh::DataError> data_error(m, "DataError", error.ptr());
  pybind11::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const semesh::ConfigError& e) {
      config_error(e.what());
    } catch (const semesh::DataError& e) {
      data_error(e.what());
    } catch (const semesh::Error& e) {
      error(e.what());
    }
  });
  m.def("plugins", &py::plugins,
        "Every plugin found (on the command line's search path and SEMESH_PLUGIN_PATH): a list of dicts with name, stage, "
        "summary, file, params (key, type, default, required, doc, min, max, choices) and usable.");
  m.attr("__version__") = SEMESH_VERSION_STRING;
  py::addMeshIo(m);
  py::addRun(m);
  py::addMap(m);
  py::addEval(m);
}
