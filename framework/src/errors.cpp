#include "semesh/errors.hpp"

namespace semesh {

std::string SourceLocation::describe() const {
  std::string out = file;
  if (line > 0) {
    out += ":" + std::to_string(line);
    if (column > 0) out += ":" + std::to_string(column);
  }
  if (!note.empty()) out += out.empty() ? note : " (" + note + ")";
  return out.empty() ? "<unknown>" : out;
}

Error::~Error() = default;

ConfigError::ConfigError(const SourceLocation& where, const std::string& message)
    : Error(where.describe() + ": error: " + message), where_(where), message_(message) {}
ConfigError::~ConfigError() = default;

DataError::DataError(const std::string& file, const std::string& message)
    : Error(file + ": error: " + message) {}
DataError::~DataError() = default;

}  // namespace semesh
