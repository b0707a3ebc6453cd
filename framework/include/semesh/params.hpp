#pragma once
// Parameter schemas declared by plugins, and the validated values a plugin receives.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "semesh/errors.hpp"
#include "semesh/export.hpp"

namespace semesh {

enum class ParamType { Bool, Int, Double, String, Path, IntList, DoubleList, StringList, Yaml };

const char* toString(ParamType t);

/// One parameter a plugin accepts: key, type, default, one-line doc, and limits.
struct ParamSpec {
  std::string key;
  ParamType type = ParamType::String;
  std::string default_yaml;  ///< default as YAML text; empty + required => must be given
  std::string doc;
  bool required = false;
  std::optional<double> min;  ///< inclusive lower bound (numbers, and each list element)
  std::optional<double> max;  ///< inclusive upper bound
  std::vector<std::string> choices;  ///< allowed values of a String parameter, if closed

  // Builders, so a schema reads as a table:
  //   ParamSpec::real("voxel_size", 0.1, "voxel edge length [m]").range(0.005, 5.0)
  static ParamSpec boolean(std::string key, bool def, std::string doc);
  static ParamSpec integer(std::string key, long long def, std::string doc);
  static ParamSpec real(std::string key, double def, std::string doc);
  static ParamSpec text(std::string key, std::string def, std::string doc);
  static ParamSpec path(std::string key, std::string def, std::string doc);
  static ParamSpec realList(std::string key, std::vector<double> def, std::string doc);
  static ParamSpec intList(std::string key, std::vector<long long> def, std::string doc);
  static ParamSpec textList(std::string key, std::vector<std::string> def, std::string doc);
  static ParamSpec yaml(std::string key, std::string def_yaml, std::string doc);
  ParamSpec range(std::optional<double> lo, std::optional<double> hi) &&;
  ParamSpec oneOf(std::vector<std::string> allowed) &&;
  ParamSpec mandatory() &&;
};

/// A value as given in YAML, with where it came from and the folder relative paths
/// resolve against (the pipeline file's folder, or the working directory for --set).
struct ParamSource {
  YAML::Node value;
  SourceLocation where;
  std::string base_dir;
};

/// Validated parameters of one stage. Every schema key is present (given or default).
class SEMESH_API ParamSet {
 public:
  ParamSet() = default;
  /// Checks `given` against `schema`: unknown keys (with did-you-mean), missing required
  /// keys, wrong types, out-of-range values, values outside `choices`.
  /// `stage_path` (e.g. "integrator") prefixes keys in messages.
  static ParamSet validate(const std::vector<ParamSpec>& schema,
                           const std::map<std::string, ParamSource>& given,
                           const std::string& stage_path, const SourceLocation& stage_where);

  bool has(const std::string& key) const { return values_.count(key) != 0; }
  bool getBool(const std::string& key) const;
  long long getInt(const std::string& key) const;
  double getDouble(const std::string& key) const;
  std::string getString(const std::string& key) const;
  /// A Path parameter, resolved against the folder of the file that set it. "" stays "".
  std::string getPath(const std::string& key) const;
  std::vector<long long> getIntList(const std::string& key) const;
  std::vector<double> getDoubleList(const std::string& key) const;
  std::vector<std::string> getStringList(const std::string& key) const;
  YAML::Node getYaml(const std::string& key) const;
  /// True when the user set the key (rather than the default being used).
  bool isGiven(const std::string& key) const;

  /// A ConfigError located at `key`'s value (for checks a plugin makes itself).
  ConfigError error(const std::string& key, const std::string& message) const;
  const SourceLocation& where(const std::string& key) const;
  const std::string& stagePath() const { return stage_path_; }
  /// Values as YAML text, for reports ("key: value" per line, schema order).
  std::map<std::string, std::string> asText() const;

 private:
  struct Entry {
    ParamSpec spec;
    ParamSource source;
    bool given = false;
  };
  const Entry& entry(const std::string& key) const;
  std::map<std::string, Entry> values_;
  std::string stage_path_;
  SourceLocation stage_where_;
};

/// A YAML node's position as a SourceLocation in `file`.
SourceLocation locationOf(const YAML::Node& node, const std::string& file);

}  // namespace semesh
