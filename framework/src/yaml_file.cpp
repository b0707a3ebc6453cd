#include "yaml_file.hpp"

#include <fstream>
#include <sstream>

namespace semesh::detail {

YAML::Node loadYamlFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(SourceLocation{path, -1, -1, ""}, "cannot open the file (does it exist and is it readable?)");
  std::stringstream buffer;
  buffer << in.rdbuf();
  try {
    return YAML::Load(buffer.str());
  } catch (const YAML::Exception& e) {
    SourceLocation where{path, -1, -1, ""};
    if (!e.mark.is_null()) {
      where.line = e.mark.line + 1;
      where.column = e.mark.column + 1;
    }
    throw ConfigError(where, "malformed YAML: " + e.msg);
  }
}

}  // namespace semesh::detail
