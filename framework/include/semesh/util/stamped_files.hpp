#pragma once
// Files named by their time stamp (<stamp_ns>.<ext>, as masks and images are stored), and
// the nearest one to a given time.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "semesh/export.hpp"
#include "semesh/time.hpp"

namespace semesh {

class SEMESH_API StampedFiles {
 public:
  StampedFiles() = default;
  /// Indexes files in `folder` whose stem is an integer stamp in ns (or a decimal number
  /// of seconds) and whose extension is one of `extensions` (".png", ...). Other files
  /// are ignored.
  StampedFiles(const std::string& folder, const std::vector<std::string>& extensions);
  /// The file closest to t within `tolerance` ns, if any.
  std::optional<std::string> nearest(Timestamp t, Timestamp tolerance) const;
  std::size_t size() const { return files_.size(); }
  const std::map<Timestamp, std::string>& files() const { return files_; }
  const std::string& folder() const { return folder_; }

  /// A stamp from a file stem: "1700000000030000000" (ns) or "1700000000.03" (s).
  static std::optional<Timestamp> parseStamp(const std::string& stem);

 private:
  std::string folder_;
  std::map<Timestamp, std::string> files_;
};

/// Per-camera folders under `root`: root/<camera name> (cam0, cam1, ...) when such a
/// folder exists, else `root` itself for every camera.
SEMESH_API std::vector<std::string> cameraFolders(const std::string& root, const std::vector<std::string>& camera_names);

}  // namespace semesh
