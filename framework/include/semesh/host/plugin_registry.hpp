#pragma once
#include <memory>
#include <string>
#include <vector>

#include "semesh/errors.hpp"
#include "semesh/export.hpp"
#include "semesh/plugin.hpp"

namespace semesh {

struct PluginInfo {
  std::string name;
  StageKind kind = StageKind::DataSource;
  std::string summary;
  std::string file;  ///< the shared library it came from
  int abi_version = 0;
  std::vector<ParamSpec> schema;
  const PluginDescriptor* descriptor = nullptr;  ///< null when rejected
  std::string rejected_because;                  ///< non-empty: found but unusable
  std::vector<std::string> shadowed_files;       ///< same name found later on the path
};

/// Finds plugin libraries (files named libsemesh_plugin_*.so) on a search path and reads
/// their descriptors. Libraries stay loaded for the life of the process, so stage objects
/// never outlive their code.
class SEMESH_API PluginRegistry {
 public:
  /// The build tree or install prefix beside libsemesh (lib/semesh/plugins), the configured
  /// install prefix, then each folder of SEMESH_PLUGIN_PATH (colon-separated).
  static std::vector<std::string> defaultSearchPath();

  explicit PluginRegistry(std::vector<std::string> search_path = defaultSearchPath());

  const std::vector<std::string>& searchPath() const { return search_path_; }
  /// Every plugin found, sorted by stage kind then name (rejected ones included).
  std::vector<const PluginInfo*> all() const;
  const PluginInfo* find(const std::string& name) const;
  /// The plugin `name` for a stage of `kind`, or a ConfigError at `where`: unknown name
  /// (closest names and all of that kind), wrong stage kind, ABI mismatch.
  const PluginInfo& require(const std::string& name, StageKind kind, const SourceLocation& where) const;
  /// Files that looked like plugins but could not be loaded, with the reason.
  const std::vector<std::pair<std::string, std::string>>& loadFailures() const { return failures_; }

 private:
  void scanFolder(const std::string& folder);
  void addLibrary(const std::string& file);

  std::vector<std::string> search_path_;
  std::vector<std::unique_ptr<PluginInfo>> plugins_;
  std::vector<std::pair<std::string, std::string>> failures_;
};

}  // namespace semesh
