#pragma once
// Loading YAML files with errors that name the file and position.
#include <string>

#include <yaml-cpp/yaml.h>

#include "semesh/errors.hpp"
#include "semesh/params.hpp"

namespace semesh::detail {

/// YAML::LoadFile, with a missing file or a syntax error turned into a ConfigError.
YAML::Node loadYamlFile(const std::string& path);

}  // namespace semesh::detail
