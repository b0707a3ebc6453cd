#pragma once
#include <memory>
#include <mutex>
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
///
/// Libraries are loaded when asked for, not when the registry is made: loading all of them
/// pulled in every plugin's dependencies (OpenCV's DNN module, PCL's I/O with VTK...) and
/// cost a run about a sixth of a second before its first scan. A plugin's file is named
/// after it (libsemesh_plugin_<name>.so, as semesh_add_plugin builds it), so find(name)
/// loads that file first; only when it is missing, broken or declares another name, and for
/// all() and loadFailures(), is every file loaded. The answers are those of loading every
/// file in search-path order: the first file declaring a name wins.
class SEMESH_API PluginRegistry {
 public:
  /// The build tree or install prefix beside libsemesh (lib/semesh/plugins), the configured
  /// install prefix, then each folder of SEMESH_PLUGIN_PATH (colon-separated).
  static std::vector<std::string> defaultSearchPath();

  explicit PluginRegistry(std::vector<std::string> search_path = defaultSearchPath());
  PluginRegistry(const PluginRegistry&) = delete;
  PluginRegistry& operator=(const PluginRegistry&) = delete;

  const std::vector<std::string>& searchPath() const { return search_path_; }
  /// Every plugin found, sorted by stage kind then name (rejected ones included).
  std::vector<const PluginInfo*> all() const;
  const PluginInfo* find(const std::string& name) const;
  /// The plugin `name` for a stage of `kind`, or a ConfigError at `where`: unknown name
  /// (closest names and all of that kind), wrong stage kind, ABI mismatch.
  const PluginInfo& require(const std::string& name, StageKind kind, const SourceLocation& where) const;
  /// Files that looked like plugins but could not be loaded, with the reason.
  const std::vector<std::pair<std::string, std::string>>& loadFailures() const;
  /// How many plugin files have been loaded so far (what a run paid for at start-up).
  std::size_t loadedFileCount() const;

 private:
  /// One file that looks like a plugin, loaded or not yet.
  struct Candidate {
    std::string file;
    bool tried = false;
    std::unique_ptr<PluginInfo> info;  ///< null until loaded, and when loading failed
    std::string failure;               ///< why loading failed
  };

  void load(Candidate& c) const;
  void loadEveryFile() const;
  /// The first loaded file declaring `name`, in search-path order.
  const PluginInfo* firstLoaded(const std::string& name) const;
  const PluginInfo* findLocked(const std::string& name) const;

  std::vector<std::string> search_path_;
  mutable std::vector<Candidate> candidates_;  ///< search-path order, then file names sorted
  mutable bool every_file_loaded_ = false;
  mutable std::vector<std::pair<std::string, std::string>> failures_;
  mutable std::recursive_mutex mutex_;
};

}  // namespace semesh
