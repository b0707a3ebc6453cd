#pragma once
// Loading YAML files with errors that name the file and position.
#include <string>

#include <yaml-cpp/yaml.h>

#include "semesh/errors.hpp"
#include "semesh/params.hpp"

namespace semesh::detail {

/// Mappings and sequences nested deeper than this are refused (semesh's own files nest 4).
constexpr int kMaxNesting = 64;

/// YAML::LoadFile, with a missing file, a syntax error, a file that is not a regular one
/// or larger than 1 MiB, and nesting deeper than kMaxNesting turned into a ConfigError.
YAML::Node loadYamlFile(const std::string& path);
/// The same checks on a file's size and kind, returning its text.
std::string readYamlText(const std::string& path);
/// Parses `text` (of file `path`, for the errors) with loadYamlFile's checks.
YAML::Node parseYamlText(const std::string& text, const std::string& path);

}  // namespace semesh::detail
