#include "semesh/host/config.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <boost/filesystem.hpp>

#include "semesh/log.hpp"

#include "semesh/util/text_match.hpp"
#include "pipeline_vars.hpp"
#include "yaml_file.hpp"

namespace semesh {

namespace fs = boost::filesystem;

bool isListStage(StageKind kind) {
  return kind == StageKind::ProjectionFilter || kind == StageKind::Exporter || kind == StageKind::Observer;
}

std::vector<const StageConfig*> PipelineConfig::stagesOf(StageKind kind) const {
  std::vector<const StageConfig*> out;
  for (const auto& s : stages)
    if (s.kind == kind && s.enabled) out.push_back(&s);
  return out;
}

double checkVoxelSize(const YAML::Node& value, const SourceLocation& where, const std::string& key) {
  double x = 0;
  try {
    x = value.as<double>();
  } catch (const YAML::Exception&) {
    throw ConfigError(where, "'" + key + "': wrong type: expected a number (the voxel edge in metres)");
  }
  if (!(x >= 0.005 && x <= 5.0))  // written so that NaN fails too
    throw ConfigError(where, "'" + key + "': value " + std::to_string(x) + " is out of range [0.005, 5] m");
  return x;
}

std::optional<double> takeDeprecatedVoxelSize(std::map<std::string, ParamSource>& params) {
  const auto it = params.find("voxel_size");
  if (it == params.end()) return std::nullopt;
  const double v = checkVoxelSize(it->second.value, it->second.where, "integrator.voxel_size");
  std::ostringstream text;
  text << it->second.where.describe() << ": 'integrator.voxel_size' is deprecated: the map owns the voxel size, write map: {voxel_size: "
       << v << "} (or --set map.voxel_size=" << v << ")";
  logWarn(text.str());
  params.erase(it);
  return v;
}

namespace {

const std::vector<std::string> kTopLevelKeys{"name", "description", "calibration", "classes", "run", "map", "base", "set", "vars"};
const std::vector<std::string> kMapKeys{"voxel_size"};
const std::vector<std::string> kCalibrationKeys{"camchain", "lidar_imu"};
const std::vector<std::string> kRunKeys{"queue_depth", "camera_window", "reorder_window", "log_interval", "overlap_stages"};

std::vector<std::string> allTopLevelKeys() {
  std::vector<std::string> keys = kTopLevelKeys;
  for (StageKind k : allStageKinds()) keys.push_back(stageKey(k));
  return keys;
}

bool stageKindOf(const std::string& key, StageKind& kind) {
  for (StageKind k : allStageKinds())
    if (key == stageKey(k)) {
      kind = k;
      return true;
    }
  return false;
}

std::string resolvePath(const std::string& p, const std::string& base_dir) {
  if (p.empty()) return p;
  fs::path path(p);
  if (path.is_relative()) path = fs::path(base_dir) / path;
  return path.lexically_normal().string();
}

void applyOverride(const std::string& text, PipelineConfig& cfg, const SourceLocation& where, const std::string& cwd);

class ConfigReader {
 public:
  /// `chain`: the files whose `base:` led here, outermost first (cycles and depth are
  /// checked against it).
  /// `vars`: variable overrides, the last of a name winning (a variant's `set:` entries,
  /// then the command line's).
  /// `base_dir`: where the file's relative paths resolve ("" = the file's folder).
  explicit ConfigReader(std::string file, std::vector<std::string> chain = {}, std::vector<detail::VarOverride> vars = {},
                        const std::string& base_dir = "")
      : file_(std::move(file)), chain_(std::move(chain)), vars_(std::move(vars)) {
    base_dir_ = base_dir.empty() ? fs::absolute(fs::path(file_)).parent_path().string() : fs::absolute(base_dir).string();
    chain_.push_back(fs::weakly_canonical(fs::absolute(fs::path(file_))).string());
  }

  PipelineConfig read() {
    PipelineConfig cfg;
    cfg.file = file_;
    const YAML::Node root = loadExpanded(cfg.vars);
    if (!root.IsMap())
      throw ConfigError(SourceLocation{file_, 1, 1, ""}, "a pipeline file must be a mapping of stage keys (source, odometry, ...)");
    const auto known = allTopLevelKeys();
    if (root["base"]) return readVariant(root);
    for (const auto& kv : root) {
      const std::string key = kv.first.as<std::string>("");
      const SourceLocation where = locationOf(kv.first, file_);
      StageKind kind;
      if (stageKindOf(key, kind)) {
        readStage(kind, key, kv.second, where, cfg);
      } else if (key == "name") {
        cfg.name = scalar(kv.second, key);
      } else if (key == "description") {
        cfg.description = scalar(kv.second, key);
      } else if (key == "classes") {
        const std::string spec = scalar(kv.second, key);
        cfg.classes = spec == "ade20k" ? spec : resolvePath(spec, base_dir_);
      } else if (key == "calibration") {
        readCalibration(kv.second, cfg);
      } else if (key == "run") {
        readRun(kv.second, cfg);
      } else if (key == "map") {
        readMap(kv.second, cfg);
      } else if (key == "vars") {
        // expanded into the text before it was parsed (loadExpanded)
      } else if (key == "set") {
        throw ConfigError(where, "'set' applies overrides to a 'base' pipeline: add base: <pipeline.yaml>");
      } else {
        throw ConfigError(where, "unknown top-level key '" + key + "'" + didYouMean(key, known) +
                                     "; known keys: " + joinNames(known));
      }
    }
    if (cfg.name.empty()) cfg.name = fs::path(file_).stem().string();
    takeVoxelSizeFromIntegrator(cfg);
    return cfg;
  }

 private:
  /// A variant: `base: FILE` (read first), then `set:` overrides as on the command line,
  /// located in this file and resolving paths from its folder; `name` and `description`
  /// may be replaced. Ablation grids are written this way (configs/ablations/).
  PipelineConfig readVariant(const YAML::Node& root) {
    const YAML::Node base = root["base"];
    const std::string base_file = resolvePath(scalar(base, "base"), base_dir_);
    if (!fs::exists(base_file)) throw ConfigError(locationOf(base, file_), "'base': no such file " + base_file);
    if (base_file == fs::absolute(file_).string()) throw ConfigError(locationOf(base, file_), "'base' names this file itself");
    const std::string canonical = fs::weakly_canonical(fs::path(base_file)).string();
    auto chainText = [&] {
      std::string text;
      for (const auto& f : chain_) text += f + " -> ";
      return text + canonical;
    };
    if (std::find(chain_.begin(), chain_.end(), canonical) != chain_.end())
      throw ConfigError(locationOf(base, file_), "'base' makes a cycle: " + chainText());
    if (chain_.size() >= kMaxBaseDepth)
      throw ConfigError(locationOf(base, file_), "'base' chains more than " + std::to_string(kMaxBaseDepth) + " files: " + chainText());
    // The variant's own variable settings reach the base before the command line's.
    std::vector<detail::VarOverride> vars;
    if (root["set"] && root["set"].IsSequence())
      for (const auto& item : root["set"]) {
        detail::VarOverride v;
        SourceLocation where = locationOf(item, file_);
        where.note = "set: " + item.as<std::string>("");
        if (item.IsScalar() && detail::parseVarOverride(item.Scalar(), where, base_dir_, v)) vars.push_back(v);
      }
    vars.insert(vars.end(), vars_.begin(), vars_.end());
    PipelineConfig cfg = ConfigReader(base_file, chain_, vars).read();
    cfg.file = file_;
    cfg.name = fs::path(file_).stem().string();
    for (const auto& kv : root) {
      const std::string key = kv.first.as<std::string>("");
      if (key == "base") continue;
      if (key == "name") cfg.name = scalar(kv.second, key);
      else if (key == "description") cfg.description = scalar(kv.second, key);
      else if (key == "set") {
        if (!kv.second.IsSequence())
          throw ConfigError(locationOf(kv.second, file_), "'set': expected a list of stage.key=value overrides");
        for (const auto& item : kv.second) {
          SourceLocation where = locationOf(item, file_);
          where.note = "set: " + scalar(item, "set");
          if (item.Scalar().rfind("vars.", 0) == 0) continue;  // given to the base above
          applyOverride(detail::expandVarsInOverride(item.Scalar(), cfg.vars, where), cfg, where, base_dir_);
        }
      } else {
        throw ConfigError(locationOf(kv.first, file_), "a file with 'base' may only give name, description and set, not '" + key + "'");
      }
    }
    return cfg;
  }

  std::string scalar(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) throw ConfigError(locationOf(n, file_), "'" + key + "': expected a single value");
    return n.Scalar();
  }

  void readCalibration(const YAML::Node& n, PipelineConfig& cfg) const {
    if (!n.IsMap()) throw ConfigError(locationOf(n, file_), "'calibration': expected a mapping with camchain and/or lidar_imu");
    for (const auto& kv : n) {
      const std::string key = kv.first.as<std::string>("");
      if (key == "camchain") cfg.camchain_file = resolvePath(scalar(kv.second, "calibration.camchain"), base_dir_);
      else if (key == "lidar_imu") cfg.lidar_imu_file = resolvePath(scalar(kv.second, "calibration.lidar_imu"), base_dir_);
      else
        throw ConfigError(locationOf(kv.first, file_), "unknown key 'calibration." + key + "'" +
                                                           didYouMean(key, kCalibrationKeys) + "; known: " + joinNames(kCalibrationKeys));
    }
  }

  void readMap(const YAML::Node& n, PipelineConfig& cfg) const {
    if (!n.IsMap()) throw ConfigError(locationOf(n, file_), "'map': expected a mapping, e.g. {voxel_size: 0.1}");
    for (const auto& kv : n) applyMapKey(kv.first.as<std::string>(""), kv.second, locationOf(kv.second, file_), cfg.map);
  }

  /// The file's `integrator.voxel_size` (the deprecated name) becomes map.voxel_size; the
  /// file may not give both with different values.
  void takeVoxelSizeFromIntegrator(PipelineConfig& cfg) const {
    for (StageConfig& s : cfg.stages) {
      if (s.kind != StageKind::Integrator) continue;
      const auto it = s.params.find("voxel_size");
      if (it == s.params.end()) continue;
      const SourceLocation where = it->second.where;
      const double v = *takeDeprecatedVoxelSize(s.params);
      if (!cfg.map.voxel_size_where.file.empty() && v != cfg.map.voxel_size)
        throw ConfigError(where, "'integrator.voxel_size' (" + std::to_string(v) + ") contradicts 'map.voxel_size' (" +
                                     std::to_string(cfg.map.voxel_size) + ", " + cfg.map.voxel_size_where.describe() + "): give only map.voxel_size");
      cfg.map.voxel_size = v;
      cfg.map.voxel_size_where = where;
    }
  }

 public:
  static void applyMapKey(const std::string& key, const YAML::Node& v, const SourceLocation& where, MapSettings& map) {
    if (key == "voxel_size") {
      map.voxel_size = checkVoxelSize(v, where, "map.voxel_size");
      map.voxel_size_where = where;
    } else {
      throw ConfigError(where, "unknown key 'map." + key + "'" + didYouMean(key, kMapKeys) + "; known: " + joinNames(kMapKeys));
    }
  }

 private:
  void readRun(const YAML::Node& n, PipelineConfig& cfg) const {
    if (!n.IsMap()) throw ConfigError(locationOf(n, file_), "'run': expected a mapping");
    for (const auto& kv : n) applyRunKey(kv.first.as<std::string>(""), kv.second, locationOf(kv.second, file_), cfg.run);
  }

 public:
  static void applyRunKey(const std::string& key, const YAML::Node& v, const SourceLocation& where, RunSettings& run) {
    auto number = [&](double lo, double hi) {
      double x = 0;
      try {
        x = v.as<double>();
      } catch (const YAML::Exception&) {
        throw ConfigError(where, "'run." + key + "': wrong type: expected a number");
      }
      if (!(x >= lo && x <= hi))  // written so that NaN fails too
        throw ConfigError(where, "'run." + key + "': value " + std::to_string(x) + " is out of range [" +
                                     std::to_string(lo) + ", " + std::to_string(hi) + "]");
      return x;
    };
    if (key == "queue_depth") run.queue_depth = static_cast<std::size_t>(number(1, 100000));
    else if (key == "camera_window") run.camera_window_s = number(0, 10);
    else if (key == "reorder_window") run.reorder_window_s = number(0, kMaxReorderWindowS);
    else if (key == "log_interval") run.log_interval_s = number(0.1, 3600);
    else if (key == "overlap_stages") {
      try {
        run.overlap_stages = v.as<bool>();
      } catch (const YAML::Exception&) {
        throw ConfigError(where, "'run.overlap_stages': wrong type: expected true or false");
      }
    } else
      throw ConfigError(where, "unknown key 'run." + key + "'" + didYouMean(key, kRunKeys) + "; known: " + joinNames(kRunKeys));
  }

 private:
  void readStage(StageKind kind, const std::string& key, const YAML::Node& n, const SourceLocation& where,
                 PipelineConfig& cfg) const {
    if (isListStage(kind)) {
      if (!n.IsSequence())
        throw ConfigError(locationOf(n, file_), "'" + key + "': expected a list of stages, each {plugin: name, ...}");
      for (std::size_t i = 0; i < n.size(); ++i)
        cfg.stages.push_back(readOne(kind, key + "[" + std::to_string(i) + "]", n[i]));
      return;
    }
    for (const auto& s : cfg.stages)
      if (s.kind == kind)
        throw ConfigError(where, "'" + key + "' is given twice (first at " + s.where.describe() + ")");
    cfg.stages.push_back(readOne(kind, key, n));
  }

  StageConfig readOne(StageKind kind, const std::string& path, const YAML::Node& n) const {
    StageConfig sc;
    sc.kind = kind;
    sc.path = path;
    sc.where = locationOf(n, file_);
    if (!n.IsMap())
      throw ConfigError(sc.where, "'" + path + "': expected a mapping {plugin: name, key: value, ...}");
    for (const auto& kv : n) {
      const std::string key = kv.first.as<std::string>("");
      const SourceLocation kw = locationOf(kv.second, file_);
      if (key == "plugin") {
        sc.plugin = scalar(kv.second, path + ".plugin");
        sc.plugin_where = kw;
      } else if (key == "enabled") {
        try {
          sc.enabled = kv.second.as<bool>();
        } catch (const YAML::Exception&) {
          throw ConfigError(kw, "'" + path + ".enabled': wrong type: expected true or false");
        }
      } else {
        if (sc.params.count(key))
          throw ConfigError(locationOf(kv.first, file_), "'" + path + "." + key + "' is given twice");
        sc.params[key] = ParamSource{kv.second, kw, base_dir_};
      }
    }
    if (sc.plugin.empty()) throw ConfigError(sc.where, "missing required key '" + path + ".plugin' (which plugin runs this stage)");
    return sc;
  }

  YAML::Node loadExpanded(std::map<std::string, std::string>& values) const {
    return detail::parseYamlText(detail::expandPipelineVars(detail::readYamlText(file_), file_, vars_, values), file_);
  }

  std::string file_;
  std::string base_dir_;
  std::vector<std::string> chain_;  ///< canonical paths, this file last
  std::vector<detail::VarOverride> vars_;
  static constexpr std::size_t kMaxBaseDepth = 16;
};

std::vector<std::string> splitDots(const std::string& s) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : s) {
    if (c == '.') {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  parts.push_back(cur);
  return parts;
}

void applyOverride(const std::string& text, PipelineConfig& cfg, const SourceLocation& where, const std::string& cwd);

void applyOverride(const std::string& text, PipelineConfig& cfg) {
  applyOverride(text, cfg, SourceLocation{"command line", -1, -1, "--set " + text}, fs::current_path().string());
}

/// `stage+=plugin` or `stage+={plugin: NAME, key: value, ...}`: a new entry at the end of a
/// list stage (filters, exporters, observers), so that a variant can add a viewer or an
/// exporter without a copy of the pipeline.
void appendListEntry(const std::string& head, const std::string& rhs, const YAML::Node& value, PipelineConfig& cfg,
                     const SourceLocation& where, const std::string& cwd) {
  StageKind kind;
  if (!stageKindOf(head, kind)) {
    const auto known = allTopLevelKeys();
    throw ConfigError(where, "unknown stage '" + head + "'" + didYouMean(head, known) + "; known: " + joinNames(known));
  }
  if (!isListStage(kind))
    throw ConfigError(where, "'" + head + "' is one stage, not a list: choose its plugin with " + head + ".plugin=NAME");
  std::size_t entries = 0;
  for (const auto& s : cfg.stages) entries += s.kind == kind;
  StageConfig sc;
  sc.kind = kind;
  sc.path = head + "[" + std::to_string(entries) + "]";
  sc.where = sc.plugin_where = where;
  if (value.IsScalar()) {
    sc.plugin = rhs;
  } else if (value.IsMap()) {
    for (const auto& kv : value) {
      const std::string key = kv.first.as<std::string>("");
      if (key == "plugin") {
        sc.plugin = kv.second.as<std::string>("");
      } else if (key == "enabled") {
        try {
          sc.enabled = kv.second.as<bool>();
        } catch (const YAML::Exception&) {
          throw ConfigError(where, "'" + head + "+=': 'enabled' expects true or false");
        }
      } else {
        sc.params[key] = ParamSource{kv.second, where, cwd};
      }
    }
  }
  if (sc.plugin.empty())
    throw ConfigError(where, "'" + head + "+=' adds an entry: give a plugin name or {plugin: NAME, key: value, ...}");
  cfg.stages.push_back(sc);
}

/// One stage.key=value override; `cwd` resolves relative paths in it.
void applyOverride(const std::string& text, PipelineConfig& cfg, const SourceLocation& where, const std::string& cwd) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError(where, "an override has the form stage.key=value");
  const std::string lhs = text.substr(0, eq);
  const std::string rhs = text.substr(eq + 1);
  YAML::Node value;
  try {
    value = YAML::Load(rhs);
  } catch (const YAML::Exception& e) {
    throw ConfigError(where, "the value '" + rhs + "' is not valid YAML: " + e.msg);
  }
  if (lhs.size() > 1 && lhs.back() == '+') {
    appendListEntry(lhs.substr(0, lhs.size() - 1), rhs, value, cfg, where, cwd);
    return;
  }
  const auto parts = splitDots(lhs);
  const std::string& head = parts[0];
  StageKind kind;
  if (head == "name" && parts.size() == 1) {
    cfg.name = rhs;
    return;
  }
  if (head == "classes" && parts.size() == 1) {
    cfg.classes = rhs == "ade20k" ? rhs : resolvePath(rhs, cwd);
    return;
  }
  if (head == "calibration" && parts.size() == 2) {
    if (parts[1] == "camchain") cfg.camchain_file = resolvePath(rhs, cwd);
    else if (parts[1] == "lidar_imu") cfg.lidar_imu_file = resolvePath(rhs, cwd);
    else
      throw ConfigError(where, "unknown key 'calibration." + parts[1] + "'" + didYouMean(parts[1], kCalibrationKeys));
    return;
  }
  if (head == "run" && parts.size() == 2) {
    ConfigReader::applyRunKey(parts[1], value, where, cfg.run);
    return;
  }
  if (head == "map" && parts.size() == 2) {
    ConfigReader::applyMapKey(parts[1], value, where, cfg.map);
    return;
  }
  if (head == "integrator" && parts.size() == 2 && parts[1] == "voxel_size") {
    std::map<std::string, ParamSource> alias{{"voxel_size", ParamSource{value, where, cwd}}};
    cfg.map.voxel_size = *takeDeprecatedVoxelSize(alias);
    cfg.map.voxel_size_where = where;
    return;
  }
  if (!stageKindOf(head, kind)) {
    const auto known = allTopLevelKeys();
    throw ConfigError(where, "unknown stage '" + head + "'" + didYouMean(head, known) + "; known: " + joinNames(known));
  }
  // Find (or create) the stage the override addresses.
  StageConfig* target = nullptr;
  std::size_t key_at = 1;
  if (isListStage(kind)) {
    if (parts.size() < 3)
      throw ConfigError(where, "'" + head + "' is a list: address an entry by plugin name or position, e.g. " + head +
                                   ".0.key=value or " + head + ".<plugin>.key=value");
    std::vector<StageConfig*> entries;
    for (auto& s : cfg.stages)
      if (s.kind == kind) entries.push_back(&s);
    const std::string& sel = parts[1];
    const bool numeric = !sel.empty() && sel.find_first_not_of("0123456789") == std::string::npos;
    if (numeric) {
      const std::size_t i = std::stoul(sel);
      if (i >= entries.size())
        throw ConfigError(where, "'" + head + "' has " + std::to_string(entries.size()) + " entries, no entry " + sel);
      target = entries[i];
    } else {
      std::vector<std::string> names;
      for (auto* e : entries) {
        names.push_back(e->plugin);
        if (e->plugin == sel && !target) target = e;
      }
      if (!target)
        throw ConfigError(where, "no entry with plugin '" + sel + "' in '" + head + "'" + didYouMean(sel, names) +
                                     (names.empty() ? "" : "; entries: " + joinNames(names)));
    }
    key_at = 2;
  } else {
    for (auto& s : cfg.stages)
      if (s.kind == kind) target = &s;
    if (!target) {
      cfg.stages.push_back(StageConfig{});
      target = &cfg.stages.back();
      target->kind = kind;
      target->path = head;
      target->where = where;
    }
  }
  if (parts.size() != key_at + 1)
    throw ConfigError(where, "an override has the form stage.key=value (one key after the stage)");
  const std::string& key = parts[key_at];
  if (key == "plugin") {
    target->plugin = rhs;
    target->plugin_where = where;
    target->params.clear();  // another plugin: the old plugin's keys no longer apply
  } else if (key == "enabled") {
    try {
      target->enabled = value.as<bool>();
    } catch (const YAML::Exception&) {
      throw ConfigError(where, "'" + lhs + "': wrong type: expected true or false");
    }
  } else {
    target->params[key] = ParamSource{value, where, cwd};
  }
}

/// A pipeline that meshes and names no exporters writes DIR/mesh.ply and DIR/mesh.usda.
void addDefaultExporters(PipelineConfig& cfg, const std::string& file) {
  bool mesher = false, exporters = false;
  for (const auto& s : cfg.stages) {
    mesher |= s.kind == StageKind::Mesher;
    exporters |= s.kind == StageKind::Exporter;
  }
  if (!mesher || exporters) return;
  for (const char* plugin : {"ply", "usd"}) {
    StageConfig sc;
    sc.kind = StageKind::Exporter;
    sc.path = std::string("exporters[") + (plugin[0] == 'p' ? "0" : "1") + "]";
    sc.plugin = plugin;
    sc.where = SourceLocation{file, -1, -1, "default exporter (the pipeline meshes and names no exporters)"};
    cfg.stages.push_back(sc);
  }
}

}  // namespace

PipelineConfig loadPipelineConfig(const std::string& file, const std::vector<std::string>& overrides) {
  return loadPipelineConfigAt(file, "", overrides);
}

PipelineConfig loadPipelineConfigAt(const std::string& file, const std::string& base_dir, const std::vector<std::string>& overrides) {
  // Variables shape the file's text, so they are taken before it is read.
  std::vector<detail::VarOverride> vars;
  std::vector<std::string> rest;
  for (const auto& o : overrides) {
    detail::VarOverride v;
    if (detail::parseVarOverride(o, SourceLocation{"command line", -1, -1, "--set " + o}, fs::current_path().string(), v)) vars.push_back(v);
    else rest.push_back(o);
  }
  PipelineConfig cfg = ConfigReader(file, {}, vars, base_dir).read();
  addDefaultExporters(cfg, file);  // before overrides, so that --set can address them
  for (const auto& o : rest)
    applyOverride(detail::expandVarsInOverride(o, cfg.vars, SourceLocation{"command line", -1, -1, "--set " + o}), cfg);
  addDefaultExporters(cfg, file);  // and after, for a mesher the overrides added
  for (const auto& s : cfg.stages)
    if (s.plugin.empty())
      throw ConfigError(s.where, "stage '" + s.path + "' has no plugin: add " + s.path + ".plugin=<name>");
  return cfg;
}

}  // namespace semesh
