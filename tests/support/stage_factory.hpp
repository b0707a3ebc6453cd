#pragma once
// Creating a plugin's stage from YAML text in a test, through the real plugin loader.
#include <list>
#include <memory>
#include <string>

#include <yaml-cpp/yaml.h>

#include "semesh/host/plugin_registry.hpp"

namespace semesh::test {

inline const PluginRegistry& builtRegistry() {
  static const PluginRegistry r(PluginRegistry::defaultSearchPath());
  return r;
}

/// The stage `plugin` with parameters `yaml_params` (a YAML mapping, "" for defaults;
/// its `voxel_size` is the map's, default 0.1).
template <typename T>
std::unique_ptr<T> makeStage(StageKind kind, const std::string& plugin, const std::string& yaml_params,
                             const Calibration& calib = Calibration{}, const ClassTable& classes = ClassTable::ade20k(),
                             const std::string& out_dir = "") {
  // Stages may keep references to the calibration and class table: keep copies alive.
  static std::list<Calibration> calibs;
  static std::list<ClassTable> tables;
  calibs.push_back(calib);
  tables.push_back(classes);
  const PluginInfo& info = builtRegistry().require(plugin, kind, SourceLocation{"test", 1, 1, ""});
  std::map<std::string, ParamSource> given;
  if (!yaml_params.empty())
    for (const auto& kv : YAML::Load(yaml_params)) given[kv.first.as<std::string>()] = ParamSource{kv.second, SourceLocation{"test", 1, 1, ""}, ""};
  // `voxel_size` in the YAML is the map's voxel size the stage is told (map.voxel_size in
  // a pipeline), not a parameter of the stage.
  double voxel_size = 0.1;
  if (const auto it = given.find("voxel_size"); it != given.end()) {
    voxel_size = it->second.value.as<double>();
    given.erase(it);
  }
  const ParamSet params = ParamSet::validate(info.schema, given, stageKey(kind), SourceLocation{"test", 1, 1, ""});
  std::unique_ptr<Stage> s = info.descriptor->create(StageInit{params, calibs.back(), tables.back(), out_dir, voxel_size});
  T* typed = dynamic_cast<T*>(s.get());
  if (!typed) throw Error("plugin " + plugin + " is not of the expected kind");
  s.release();
  return std::unique_ptr<T>(typed);
}

}  // namespace semesh::test
