#include "yaml_file.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include <boost/filesystem.hpp>
#include <yaml-cpp/depthguard.h>

namespace semesh::detail {

namespace {

/// Deepest nesting of mappings and sequences below `n` (a scalar is depth 0).
int nestingDepth(const YAML::Node& n, int limit) {
  if (!n.IsMap() && !n.IsSequence()) return 0;
  if (limit <= 0) return 1;  // deeper than anyone asks about: stop walking
  int deepest = 0;
  for (const auto& child : n) {
    const YAML::Node& value = n.IsMap() ? child.second : static_cast<const YAML::Node&>(child);
    deepest = std::max(deepest, nestingDepth(value, limit - 1));
  }
  return deepest + 1;
}

}  // namespace

std::string readYamlText(const std::string& path) {
  // A FIFO or a device would hang the reader or fill the memory (/dev/zero): only regular
  // files, and none larger than any pipeline, class table or calibration is (a few kB).
  // yaml-cpp needs about 250 bytes of memory per byte of a long flow list, so the limit is
  // also what keeps a hostile file from taking gigabytes: 1 MiB costs at most ~250 MiB.
  constexpr std::uintmax_t kMaxBytes = 1u << 20;
  boost::system::error_code ec;
  const auto status = boost::filesystem::status(path, ec);
  if (!ec && boost::filesystem::exists(status) && !boost::filesystem::is_regular_file(status))
    throw ConfigError(SourceLocation{path, -1, -1, ""}, "is not a regular file (a folder, FIFO or device cannot be a YAML file)");
  if (!ec && boost::filesystem::is_regular_file(status) && boost::filesystem::file_size(path, ec) > kMaxBytes)
    throw ConfigError(SourceLocation{path, -1, -1, ""}, "is larger than 1 MiB: not a YAML file semesh reads (pipelines, class tables and calibrations are a few kB)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(SourceLocation{path, -1, -1, ""}, "cannot open the file (does it exist and is it readable?)");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

YAML::Node loadYamlFile(const std::string& path) { return parseYamlText(readYamlText(path), path); }

YAML::Node parseYamlText(const std::string& text, const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::DeepRecursion& e) {
    // yaml-cpp stops at 500 levels with the message "bad file"; say what is wrong.
    throw ConfigError(SourceLocation{path, e.mark.line + 1, e.mark.column + 1, ""},
                      "malformed YAML: nested more than " + std::to_string(kMaxNesting) + " levels deep");
  } catch (const YAML::Exception& e) {
    SourceLocation where{path, -1, -1, ""};
    if (!e.mark.is_null()) {
      where.line = e.mark.line + 1;
      where.column = e.mark.column + 1;
    }
    throw ConfigError(where, "malformed YAML: " + e.msg);
  }
  // No file semesh reads nests deeper than a handful of levels; walking a deeper one
  // recursively is how parsers and their users run out of stack.
  if (nestingDepth(root, kMaxNesting) > kMaxNesting)
    throw ConfigError(SourceLocation{path, -1, -1, ""}, "malformed YAML: nested more than " + std::to_string(kMaxNesting) + " levels deep");
  return root;
}

}  // namespace semesh::detail
