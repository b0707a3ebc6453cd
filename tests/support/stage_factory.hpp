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

/// The stage `plugin` with parameters `yaml_params` (a YAML mapping, "" for defaults).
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
  const ParamSet params = ParamSet::validate(info.schema, given, stageKey(kind), SourceLocation{"test", 1, 1, ""});
  std::unique_ptr<Stage> s = info.descriptor->create(StageInit{params, calibs.back(), tables.back(), out_dir});
  T* typed = dynamic_cast<T*>(s.get());
  if (!typed) throw Error("plugin " + plugin + " is not of the expected kind");
  s.release();
  return std::unique_ptr<T>(typed);
}

}  // namespace semesh::test
