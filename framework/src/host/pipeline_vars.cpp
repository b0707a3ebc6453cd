#include "pipeline_vars.hpp"

#include <cctype>
#include <map>

#include <boost/filesystem.hpp>

#include "semesh/errors.hpp"
#include "semesh/util/text_match.hpp"
#include "../yaml_file.hpp"

namespace semesh::detail {

namespace {

bool validName(const std::string& n) {
  if (n.empty() || !(std::isalpha(static_cast<unsigned char>(n[0])) || n[0] == '_')) return false;
  for (char c : n)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  return true;
}

std::vector<std::string> namesOf(const std::map<std::string, std::string>& vars) {
  std::vector<std::string> names;
  for (const auto& kv : vars) names.push_back(kv.first);
  return names;
}

std::string listed(const std::vector<std::string>& names) {
  if (names.empty()) return "it has no vars block";
  std::string s = "its vars: ";
  for (std::size_t i = 0; i < names.size(); ++i) s += (i ? ", " : "") + names[i];
  return s;
}

/// `text` with each ${name} replaced; in a YAML file (`yaml`) comments are left alone and
/// errors name the line and column.
std::string substitute(const std::string& text, const std::map<std::string, std::string>& vars, const SourceLocation& origin, bool yaml) {
  std::string out;
  out.reserve(text.size());
  int line = 1;
  std::size_t line_start = 0;
  bool in_comment = false;
  char quote = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      line_start = i + 1;
      in_comment = false;
      quote = 0;
    } else if (yaml && !in_comment && quote == 0 && c == '#' && (i == line_start || std::isspace(static_cast<unsigned char>(text[i - 1])))) {
      in_comment = true;
    } else if (yaml && !in_comment && (c == '"' || c == '\'')) {
      quote = quote == 0 ? c : quote == c ? 0 : quote;
    }
    if (in_comment || c != '$' || i + 1 >= text.size() || text[i + 1] != '{') {
      out += c;
      continue;
    }
    SourceLocation where = origin;
    if (yaml) {
      where.line = line;
      where.column = static_cast<int>(i - line_start) + 1;
    }
    const auto close = text.find('}', i + 2);
    if (close == std::string::npos || text.find('\n', i) < close) throw ConfigError(where, "'${' without a closing '}'");
    const std::string name = text.substr(i + 2, close - i - 2);
    const auto it = vars.find(name);
    if (it == vars.end()) {
      std::vector<std::string> names;
      for (const auto& kv : vars) names.push_back(kv.first);
      throw ConfigError(where, "unknown variable '${" + name + "}'" + didYouMean(name, names) + "; " + listed(names));
    }
    out += it->second;
    i = close;
  }
  return out;
}

}  // namespace

bool parseVarOverride(const std::string& text, const SourceLocation& where, const std::string& base_dir, VarOverride& out) {
  if (text.rfind("vars.", 0) != 0) return false;
  const auto eq = text.find('=');
  if (eq == std::string::npos) throw ConfigError(where, "a variable override has the form vars.NAME=VALUE");
  out.name = text.substr(5, eq - 5);
  if (!validName(out.name)) throw ConfigError(where, "'" + out.name + "' is not a variable name (letters, digits and _)");
  out.value = text.substr(eq + 1);
  boost::filesystem::path p(out.value);
  if (!out.value.empty() && p.is_relative()) out.value = (boost::filesystem::path(base_dir) / p).lexically_normal().string();
  out.where = where;
  return true;
}

std::string expandPipelineVars(const std::string& text, const std::string& file, const std::vector<VarOverride>& given,
                               std::map<std::string, std::string>& values) {
  std::map<std::string, std::string> vars;
  values.clear();
  if (text.find("${") == std::string::npos && given.empty() && text.find("vars") == std::string::npos) return text;
  // The vars block is read from the text with every ${name} made a plain word: a use in a
  // flow mapping ({path: ${recording}/x.bag}) is not YAML until it is expanded.
  std::string plain = text;
  for (std::size_t at = plain.find("${"); at != std::string::npos; at = plain.find("${", at)) {
    const auto close = plain.find('}', at);
    if (close == std::string::npos) break;
    plain.erase(close, 1);
    plain.erase(at, 2);
  }
  const YAML::Node root = parseYamlText(plain, file);
  // A variant's own text is not expanded: its set: entries are, with its base's variables.
  if (root.IsMap() && root["base"]) return text;
  const std::string dir = boost::filesystem::absolute(boost::filesystem::path(file)).parent_path().string();
  if (root.IsMap() && root["vars"]) {
    const YAML::Node block = root["vars"];
    const auto at = [&](const YAML::Node& n) { return SourceLocation{file, n.Mark().line + 1, n.Mark().column + 1, ""}; };
    if (!block.IsMap()) throw ConfigError(at(block), "'vars': expected a mapping of names to values, e.g. {recording: ../rec}");
    for (const auto& kv : block) {
      const std::string name = kv.first.as<std::string>("");
      if (!validName(name)) throw ConfigError(at(kv.first), "'" + name + "' is not a variable name (letters, digits and _)");
      if (!kv.second.IsScalar()) throw ConfigError(at(kv.second), "'vars." + name + "': expected a single value");
      vars[name] = kv.second.Scalar();
      const boost::filesystem::path p(vars[name]);
      values[name] = p.is_relative() && !vars[name].empty() ? (boost::filesystem::path(dir) / p).lexically_normal().string() : vars[name];
    }
  }
  for (const auto& o : given) {
    if (!vars.count(o.name))
      throw ConfigError(o.where, "the pipeline " + file + " has no variable '" + o.name + "'" + didYouMean(o.name, namesOf(vars)) + "; " +
                                     listed(namesOf(vars)));
    vars[o.name] = values[o.name] = o.value;
  }
  return substitute(text, vars, SourceLocation{file, 1, 1, ""}, true);
}

std::string expandVarsInOverride(const std::string& text, const std::map<std::string, std::string>& values, const SourceLocation& where) {
  return substitute(text, values, where, false);
}

}  // namespace semesh::detail
