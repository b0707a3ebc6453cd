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
  // Listing the folders is cheap; loading a library is not (see the header).
  for (const auto& folder : search_path_) {
    boost::system::error_code ec;
    if (!fs::is_directory(folder, ec)) continue;
    std::vector<fs::path> files;
    for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec))
      if (looksLikePlugin(it->path())) files.push_back(it->path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) candidates_.push_back(Candidate{f.string(), false, nullptr, ""});
  }
}

void PluginRegistry::load(Candidate& c) const {
  if (c.tried) return;
  c.tried = true;
  const PluginDescriptor* d = nullptr;
  try {
    std::lock_guard<std::mutex> lock(g_load_mutex);
    boost::dll::shared_library lib(c.file, boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
    if (!lib.has(SEMESH_PLUGIN_SYMBOL)) {
      c.failure = "no '" SEMESH_PLUGIN_SYMBOL "' symbol (not built with SEMESH_PLUGIN)";
      return;
    }
    auto& describe = lib.get_alias<const PluginDescriptor*()>(SEMESH_PLUGIN_SYMBOL);
    d = describe();
    loadedLibraries().push_back(lib);
  } catch (const std::exception& e) {
    c.failure = std::string("cannot load: ") + e.what();
    return;
  }
  if (!d) {
    c.failure = "its descriptor is null";
    return;
  }
  auto info = std::make_unique<PluginInfo>();
  info->file = c.file;
  info->abi_version = d->abi_version;  // the first field: readable whatever the ABI
  if (d->abi_version != kPluginAbiVersion) {
    info->name = fs::path(c.file).stem().string().substr(std::string("libsemesh_plugin_").size());
    info->rejected_because = "built for plugin ABI " + std::to_string(d->abi_version) + ", this semesh has ABI " +
                             std::to_string(kPluginAbiVersion) + ": rebuild it against this semesh";
  } else {
    info->name = d->name ? d->name : "";
    info->kind = d->kind;
    info->summary = d->summary ? d->summary : "";
    info->schema = d->schema ? d->schema() : std::vector<ParamSpec>{};
    info->descriptor = d;
  }
  c.info = std::move(info);
}

void PluginRegistry::loadEveryFile() const {
  if (every_file_loaded_) return;
  every_file_loaded_ = true;
  for (auto& c : candidates_) load(c);
  // Earlier on the search path wins; the later files declaring the same name are listed.
  for (auto& c : candidates_)
    if (c.info) c.info->shadowed_files.clear();
  for (auto& c : candidates_) {
    if (!c.info) continue;
    const PluginInfo* first = firstLoaded(c.info->name);
    if (first != c.info.get()) const_cast<PluginInfo*>(first)->shadowed_files.push_back(c.file);
  }
  failures_.clear();
  for (const auto& c : candidates_)
    if (!c.failure.empty()) failures_.emplace_back(c.file, c.failure);
}

const PluginInfo* PluginRegistry::firstLoaded(const std::string& name) const {
  for (const auto& c : candidates_)
    if (c.info && c.info->name == name) return c.info.get();
  return nullptr;
}

std::vector<const PluginInfo*> PluginRegistry::all() const {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  loadEveryFile();
  std::vector<const PluginInfo*> out;
  for (const auto& c : candidates_)
    if (c.info && firstLoaded(c.info->name) == c.info.get()) out.push_back(c.info.get());
  std::sort(out.begin(), out.end(), [](const PluginInfo* a, const PluginInfo* b) {
    if (a->kind != b->kind) return static_cast<int>(a->kind) < static_cast<int>(b->kind);
    return a->name < b->name;
  });
  return out;
}

const PluginInfo* PluginRegistry::find(const std::string& name) const {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  return findLocked(name);
}

const PluginInfo* PluginRegistry::findLocked(const std::string& name) const {
  if (every_file_loaded_) return firstLoaded(name);
  const std::string file_name = "libsemesh_plugin_" + name + ".so";
  for (std::size_t i = 0; i < candidates_.size(); ++i) {
    if (fs::path(candidates_[i].file).filename() != file_name) continue;
    load(candidates_[i]);
    PluginInfo* info = candidates_[i].info.get();
    if (!info || info->name != name) break;  // not what its file name says: look at every file
    info->shadowed_files.clear();
    for (std::size_t j = i + 1; j < candidates_.size(); ++j)
      if (fs::path(candidates_[j].file).filename() == file_name) info->shadowed_files.push_back(candidates_[j].file);
    return info;
  }
  loadEveryFile();
  return firstLoaded(name);
}

const std::vector<std::pair<std::string, std::string>>& PluginRegistry::loadFailures() const {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  loadEveryFile();
  return failures_;
}

std::size_t PluginRegistry::loadedFileCount() const {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  return static_cast<std::size_t>(
      std::count_if(candidates_.begin(), candidates_.end(), [](const Candidate& c) { return c.tried; }));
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
