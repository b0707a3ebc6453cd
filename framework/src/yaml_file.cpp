#include "yaml_file.hpp"

#include <fstream>
#include <sstream>

#include <boost/filesystem.hpp>

namespace semesh::detail {

YAML::Node loadYamlFile(const std::string& path) {
  // A FIFO or a device would hang the reader or fill the memory (/dev/zero): only regular
  // files, and none larger than any pipeline, class table or calibration is.
  constexpr std::uintmax_t kMaxBytes = 16u << 20;
  boost::system::error_code ec;
  const auto status = boost::filesystem::status(path, ec);
  if (!ec && boost::filesystem::exists(status) && !boost::filesystem::is_regular_file(status))
    throw ConfigError(SourceLocation{path, -1, -1, ""}, "is not a regular file (a folder, FIFO or device cannot be a YAML file)");
  if (!ec && boost::filesystem::is_regular_file(status) && boost::filesystem::file_size(path, ec) > kMaxBytes)
    throw ConfigError(SourceLocation{path, -1, -1, ""}, "is larger than 16 MiB: not a YAML file semesh reads");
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
