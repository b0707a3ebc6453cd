#include "semesh/host/plugin_registry.hpp"

#include <algorithm>
#include <cstdlib>
#include <mutex>

#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/dll/shared_library.hpp>
#include <boost/filesystem.hpp>

#include "semesh/util/text_match.hpp"

#ifndef SEMESH_INSTALL_PLUGIN_DIR
#define SEMESH_INSTALL_PLUGIN_DIR ""
#endif

namespace semesh {

namespace fs = boost::filesystem;

namespace {

/// Plugin libraries are never unloaded: a stage object, an exception or a static in a
/// plugin may still refer to its code until the process exits.
std::vector<boost::dll::shared_library>& loadedLibraries() {
  static auto* libs = new std::vector<boost::dll::shared_library>();
  return *libs;
}
std::mutex g_load_mutex;

bool looksLikePlugin(const fs::path& p) {
  const std::string name = p.filename().string();
  return name.rfind("libsemesh_plugin_", 0) == 0 && p.extension() == ".so";
}

void anchor() {}

}  // namespace

std::vector<std::string> PluginRegistry::defaultSearchPath() {
  std::vector<std::string> path;
  auto add = [&](const fs::path& p) {
    if (p.empty()) return;
    const std::string s = p.lexically_normal().string();
    if (std::find(path.begin(), path.end(), s) == path.end()) path.push_back(s);
  };
  // libsemesh sits in <tree>/lib; plugins in <tree>/lib/semesh/plugins, for the build tree
  // and an installed prefix alike.
  boost::system::error_code ec;
  const fs::path self = boost::dll::symbol_location(anchor, ec);
  if (!ec) add(self.parent_path() / "semesh" / "plugins");
  add(fs::path(SEMESH_INSTALL_PLUGIN_DIR));
  if (const char* env = std::getenv("SEMESH_PLUGIN_PATH")) {
    std::string s(env), cur;
    for (char c : s + ":") {
      if (c == ':') {
        if (!cur.empty()) add(fs::path(cur));
        cur.clear();
      } else {
        cur += c;
      }
    }
  }
  return path;
}

PluginRegistry::PluginRegistry(std::vector<std::string> search_path) : search_path_(std::move(search_path)) {
  for (const auto& folder : search_path_) scanFolder(folder);
}

void PluginRegistry::scanFolder(const std::string& folder) {
  boost::system::error_code ec;
  if (!fs::is_directory(folder, ec)) return;
  std::vector<fs::path> files;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec))
    if (looksLikePlugin(it->path())) files.push_back(it->path());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) addLibrary(f.string());
}

void PluginRegistry::addLibrary(const std::string& file) {
  const PluginDescriptor* d = nullptr;
  try {
    std::lock_guard<std::mutex> lock(g_load_mutex);
    boost::dll::shared_library lib(file, boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
    if (!lib.has(SEMESH_PLUGIN_SYMBOL)) {
      failures_.emplace_back(file, "no '" SEMESH_PLUGIN_SYMBOL "' symbol (not built with SEMESH_PLUGIN)");
      return;
    }
    auto& describe = lib.get_alias<const PluginDescriptor*()>(SEMESH_PLUGIN_SYMBOL);
    d = describe();
    loadedLibraries().push_back(lib);
  } catch (const std::exception& e) {
    failures_.emplace_back(file, std::string("cannot load: ") + e.what());
    return;
  }
  if (!d) {
    failures_.emplace_back(file, "its descriptor is null");
    return;
  }
  auto info = std::make_unique<PluginInfo>();
  info->file = file;
  info->abi_version = d->abi_version;  // the first field: readable whatever the ABI
  if (d->abi_version != kPluginAbiVersion) {
    info->name = fs::path(file).stem().string().substr(std::string("libsemesh_plugin_").size());
    info->rejected_because = "built for plugin ABI " + std::to_string(d->abi_version) + ", this semesh has ABI " +
                             std::to_string(kPluginAbiVersion) + ": rebuild it against this semesh";
  } else {
    info->name = d->name ? d->name : "";
    info->kind = d->kind;
    info->summary = d->summary ? d->summary : "";
    info->schema = d->schema ? d->schema() : std::vector<ParamSpec>{};
    info->descriptor = d;
  }
  for (auto& existing : plugins_)
    if (existing->name == info->name) {
      existing->shadowed_files.push_back(file);  // earlier on the search path wins
      return;
    }
  plugins_.push_back(std::move(info));
}

std::vector<const PluginInfo*> PluginRegistry::all() const {
  std::vector<const PluginInfo*> out;
  for (const auto& p : plugins_) out.push_back(p.get());
  std::sort(out.begin(), out.end(), [](const PluginInfo* a, const PluginInfo* b) {
    if (a->kind != b->kind) return static_cast<int>(a->kind) < static_cast<int>(b->kind);
    return a->name < b->name;
  });
  return out;
}

const PluginInfo* PluginRegistry::find(const std::string& name) const {
  for (const auto& p : plugins_)
    if (p->name == name) return p.get();
  return nullptr;
}

const PluginInfo& PluginRegistry::require(const std::string& name, StageKind kind, const SourceLocation& where) const {
  const PluginInfo* p = find(name);
  if (!p) {
    std::vector<std::string> same_kind, every;
    for (const auto* q : all()) {
      every.push_back(q->name);
      if (q->descriptor && q->kind == kind) same_kind.push_back(q->name);
    }
    std::string msg = "unknown plugin '" + name + "'" + didYouMean(name, every) + "; available " + stageName(kind) +
                      " plugins: " + (same_kind.empty() ? std::string("none") : joinNames(same_kind));
    msg += " (searched: " + joinNames(search_path_) + "; add folders with SEMESH_PLUGIN_PATH)";
    throw ConfigError(where, msg);
  }
  if (!p->rejected_because.empty())
    throw ConfigError(where, "plugin '" + name + "' (" + p->file + ") is unusable: ABI mismatch, " + p->rejected_because);
  if (p->kind != kind)
    throw ConfigError(where, "plugin '" + name + "' is a " + stageName(p->kind) + " plugin, but this stage needs a " +
                                 stageName(kind) + " plugin (it belongs under '" + stageKey(p->kind) + "')");
  return *p;
}

}  // namespace semesh
