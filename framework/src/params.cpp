#include "semesh/params.hpp"

#include <boost/filesystem.hpp>
#include <cmath>
#include <sstream>

#include "semesh/util/text_match.hpp"

namespace semesh {

const char* toString(ParamType t) {
  switch (t) {
    case ParamType::Bool: return "bool";
    case ParamType::Int: return "int";
    case ParamType::Double: return "float";
    case ParamType::String: return "string";
    case ParamType::Path: return "path";
    case ParamType::IntList: return "list of int";
    case ParamType::DoubleList: return "list of float";
    case ParamType::StringList: return "list of string";
    case ParamType::Yaml: return "yaml";
  }
  return "?";
}

namespace {

ParamSpec make(std::string key, ParamType type, std::string def, std::string doc) {
  ParamSpec s;
  s.key = std::move(key);
  s.type = type;
  s.default_yaml = std::move(def);
  s.doc = std::move(doc);
  return s;
}

std::string yamlText(const YAML::Node& n) {
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

template <typename T>
std::string listText(const std::vector<T>& v) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (const auto& x : v) n.push_back(x);
  return yamlText(n);
}

std::string doubleText(double v) {
  std::ostringstream os;
  os.precision(12);
  os << v;
  return os.str();
}

std::string nodeKind(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null: return "nothing (null)";
    case YAML::NodeType::Scalar: return "'" + n.Scalar() + "'";
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Map: return "a mapping";
    default: return "an undefined value";
  }
}

bool scalarIs(const YAML::Node& n, ParamType t, double* number) {
  if (!n.IsScalar()) return false;
  try {
    switch (t) {
      case ParamType::Bool: n.as<bool>(); return true;
      case ParamType::Int: {
        const long long v = n.as<long long>();
        if (number) *number = static_cast<double>(v);
        return true;
      }
      case ParamType::Double: {
        const double v = n.as<double>();
        if (!std::isfinite(v)) return false;
        if (number) *number = v;
        return true;
      }
      default: return true;
    }
  } catch (const YAML::Exception&) {
    return false;
  }
}

ParamType elementType(ParamType t) {
  switch (t) {
    case ParamType::IntList: return ParamType::Int;
    case ParamType::DoubleList: return ParamType::Double;
    default: return ParamType::String;
  }
}

bool isList(ParamType t) {
  return t == ParamType::IntList || t == ParamType::DoubleList || t == ParamType::StringList;
}

/// Throws when `value` does not fit `spec`.
void checkValue(const ParamSpec& spec, const ParamSource& src, const std::string& full_key) {
  const YAML::Node& v = src.value;
  auto fail = [&](const std::string& what) { throw ConfigError(src.where, "'" + full_key + "': " + what); };
  if (spec.type == ParamType::Yaml) return;
  auto checkRange = [&](double x, const std::string& prefix) {
    if ((spec.min && x < *spec.min) || (spec.max && x > *spec.max)) {
      std::string range = "[" + (spec.min ? doubleText(*spec.min) : std::string("-inf")) + ", " +
                          (spec.max ? doubleText(*spec.max) : std::string("inf")) + "]";
      fail(prefix + "value " + doubleText(x) + " is out of range " + range);
    }
  };
  if (isList(spec.type)) {
    if (!v.IsSequence()) fail("wrong type: expected a " + std::string(toString(spec.type)) + ", got " + nodeKind(v));
    const ParamType et = elementType(spec.type);
    for (std::size_t i = 0; i < v.size(); ++i) {
      double x = 0;
      if (!scalarIs(v[i], et, &x))
        fail("wrong type: element " + std::to_string(i) + " should be " + toString(et) + ", got " + nodeKind(v[i]));
      if (et != ParamType::String) checkRange(x, "element " + std::to_string(i) + ": ");
    }
    return;
  }
  double x = 0;
  if (!scalarIs(v, spec.type, &x))
    fail("wrong type: expected " + std::string(toString(spec.type)) + ", got " + nodeKind(v));
  if (spec.type == ParamType::Int || spec.type == ParamType::Double) checkRange(x, "");
  if (spec.type == ParamType::String && !spec.choices.empty()) {
    const std::string s = v.Scalar();
    bool ok = false;
    for (const auto& c : spec.choices) ok = ok || c == s;
    if (!ok)
      fail("value '" + s + "' is not one of " + joinNames(spec.choices) + didYouMean(s, spec.choices));
  }
}

}  // namespace

ParamSpec ParamSpec::boolean(std::string key, bool def, std::string doc) {
  return make(std::move(key), ParamType::Bool, def ? "true" : "false", std::move(doc));
}
ParamSpec ParamSpec::integer(std::string key, long long def, std::string doc) {
  return make(std::move(key), ParamType::Int, std::to_string(def), std::move(doc));
}
ParamSpec ParamSpec::real(std::string key, double def, std::string doc) {
  return make(std::move(key), ParamType::Double, doubleText(def), std::move(doc));
}
ParamSpec ParamSpec::text(std::string key, std::string def, std::string doc) {
  return make(std::move(key), ParamType::String, yamlText(YAML::Node(def)), std::move(doc));
}
ParamSpec ParamSpec::path(std::string key, std::string def, std::string doc) {
  return make(std::move(key), ParamType::Path, yamlText(YAML::Node(def)), std::move(doc));
}
ParamSpec ParamSpec::realList(std::string key, std::vector<double> def, std::string doc) {
  // Written like real(): "[0.485, 0.456]", not yaml-cpp's round-trip "[0.48499999999999999, ...]".
  std::string text = "[";
  for (std::size_t i = 0; i < def.size(); ++i) text += (i ? ", " : "") + doubleText(def[i]);
  return make(std::move(key), ParamType::DoubleList, text + "]", std::move(doc));
}
ParamSpec ParamSpec::intList(std::string key, std::vector<long long> def, std::string doc) {
  return make(std::move(key), ParamType::IntList, listText(def), std::move(doc));
}
ParamSpec ParamSpec::textList(std::string key, std::vector<std::string> def, std::string doc) {
  return make(std::move(key), ParamType::StringList, listText(def), std::move(doc));
}
ParamSpec ParamSpec::yaml(std::string key, std::string def_yaml, std::string doc) {
  return make(std::move(key), ParamType::Yaml, std::move(def_yaml), std::move(doc));
}
ParamSpec ParamSpec::range(std::optional<double> lo, std::optional<double> hi) && {
  min = lo;
  max = hi;
  return std::move(*this);
}
ParamSpec ParamSpec::oneOf(std::vector<std::string> allowed) && {
  choices = std::move(allowed);
  return std::move(*this);
}
ParamSpec ParamSpec::mandatory() && {
  required = true;
  return std::move(*this);
}

SourceLocation locationOf(const YAML::Node& node, const std::string& file) {
  SourceLocation loc;
  loc.file = file;
  const YAML::Mark m = node.Mark();
  if (!m.is_null()) {
    loc.line = m.line + 1;
    loc.column = m.column + 1;
  }
  return loc;
}

ParamSet ParamSet::validate(const std::vector<ParamSpec>& schema, const std::map<std::string, ParamSource>& given,
                            const std::string& stage_path, const SourceLocation& stage_where) {
  ParamSet out;
  out.stage_path_ = stage_path;
  out.stage_where_ = stage_where;
  std::vector<std::string> known;
  for (const auto& s : schema) known.push_back(s.key);
  for (const auto& kv : given) {
    bool found = false;
    for (const auto& s : schema) found = found || s.key == kv.first;
    if (!found) {
      std::string hint = didYouMean(kv.first, known);
      if (hint.empty())
        hint = known.empty() ? " (this plugin takes no parameters)" : " (known keys: " + joinNames(known) + ")";
      throw ConfigError(kv.second.where, "unknown key '" + stage_path + "." + kv.first + "'" + hint);
    }
  }
  for (const auto& spec : schema) {
    Entry e;
    e.spec = spec;
    auto it = given.find(spec.key);
    const std::string full_key = stage_path + "." + spec.key;
    if (it != given.end()) {
      e.source = it->second;
      e.given = true;
    } else {
      if (spec.required)
        throw ConfigError(stage_where, "missing required key '" + full_key + "' (" + spec.doc + ")");
      e.source.value = YAML::Load(spec.default_yaml.empty() ? "~" : spec.default_yaml);
      e.source.where = stage_where;
      e.source.where.note = "default of '" + full_key + "'";
    }
    if (!(spec.type == ParamType::Yaml && !e.given)) checkValue(spec, e.source, full_key);
    out.values_.emplace(spec.key, std::move(e));
  }
  return out;
}

const ParamSet::Entry& ParamSet::entry(const std::string& key) const {
  auto it = values_.find(key);
  if (it == values_.end())
    throw Error("internal error: parameter '" + stage_path_ + "." + key + "' is not in the plugin's schema");
  return it->second;
}

bool ParamSet::getBool(const std::string& key) const { return entry(key).source.value.as<bool>(); }
long long ParamSet::getInt(const std::string& key) const { return entry(key).source.value.as<long long>(); }
double ParamSet::getDouble(const std::string& key) const { return entry(key).source.value.as<double>(); }
std::string ParamSet::getString(const std::string& key) const {
  const auto& v = entry(key).source.value;
  return v.IsNull() ? std::string() : v.as<std::string>();
}
std::string ParamSet::getPath(const std::string& key) const {
  const Entry& e = entry(key);
  const std::string p = e.source.value.IsNull() ? std::string() : e.source.value.as<std::string>();
  if (p.empty()) return p;
  boost::filesystem::path path(p);
  if (path.is_relative() && !e.source.base_dir.empty()) path = boost::filesystem::path(e.source.base_dir) / path;
  return path.lexically_normal().string();
}
std::vector<long long> ParamSet::getIntList(const std::string& key) const {
  return entry(key).source.value.as<std::vector<long long>>();
}
std::vector<double> ParamSet::getDoubleList(const std::string& key) const {
  return entry(key).source.value.as<std::vector<double>>();
}
std::vector<std::string> ParamSet::getStringList(const std::string& key) const {
  return entry(key).source.value.as<std::vector<std::string>>();
}
YAML::Node ParamSet::getYaml(const std::string& key) const { return entry(key).source.value; }
bool ParamSet::isGiven(const std::string& key) const { return entry(key).given; }
const SourceLocation& ParamSet::where(const std::string& key) const { return entry(key).source.where; }

ConfigError ParamSet::error(const std::string& key, const std::string& message) const {
  return ConfigError(where(key), "'" + stage_path_ + "." + key + "': " + message);
}

std::map<std::string, std::string> ParamSet::asText() const {
  std::map<std::string, std::string> out;
  for (const auto& kv : values_) out[kv.first] = yamlText(kv.second.source.value);
  return out;
}

}  // namespace semesh
