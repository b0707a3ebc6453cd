#pragma once
#include <stdexcept>
#include <string>

#include "semesh/export.hpp"

namespace semesh {

/// Where a configuration value came from: a file position or a command-line override.
struct SourceLocation {
  std::string file;  ///< file path, or "command line" for --set
  int line = -1;     ///< 1-based, -1 when unknown
  int column = -1;   ///< 1-based, -1 when unknown
  std::string note;  ///< e.g. the --set text that produced the value

  /// "file:line:col" (as compilers print it), or just the file, or the note.
  std::string describe() const;
};

/// Base of every error semesh reports to a user; what() is a complete sentence.
class SEMESH_API Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  ~Error() override;
};

/// A problem in a pipeline, calibration or parameter file; names where it is.
class SEMESH_API ConfigError : public Error {
 public:
  ConfigError(const SourceLocation& where, const std::string& message);
  ~ConfigError() override;
  const SourceLocation& where() const { return where_; }
  const std::string& message() const { return message_; }

 private:
  SourceLocation where_;
  std::string message_;
};

/// A problem in input data (a recording, a mask, a mesh file); names the file.
class SEMESH_API DataError : public Error {
 public:
  DataError(const std::string& file, const std::string& message);
  ~DataError() override;
};

}  // namespace semesh
