#pragma once
// Output files that no reader ever sees half-written under their names. The bytes go to a
// temporary file beside the target (same folder, so the rename is atomic), which replaces
// the target only in commit(), after a flush that succeeded. Until then, and if the write
// fails or the process dies, the previous file stays as it was. A symlink at the target is
// replaced, never followed; one at the temporary name is removed first.
#include <fstream>
#include <string>

#include "semesh/export.hpp"

namespace semesh {

class SEMESH_API AtomicFile {
 public:
  /// Opens the temporary file; throws DataError naming `path` when it cannot be created.
  explicit AtomicFile(std::string path, bool binary = true);
  /// Removes the temporary file when commit() was not reached.
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ostream& stream() { return out_; }
  /// Flushes, checks and renames into place; throws DataError naming the target when any
  /// of it fails (the target is then untouched).
  void commit();
  const std::string& path() const { return path_; }

  /// For writers that take a file name (PCL): the temporary name to write to, then
  /// commitWritten() renames it into place (the same checks).
  static std::string temporaryFor(const std::string& path);
  static void commitWritten(const std::string& temporary, const std::string& path);

 private:
  std::string path_, tmp_;
  std::ofstream out_;
  bool committed_ = false;
};

/// Writes `text` to `path` through an AtomicFile.
SEMESH_API void writeFileAtomically(const std::string& path, const std::string& text);

}  // namespace semesh
