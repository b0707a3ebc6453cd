#pragma once
// A PCD file's header checked against its own body before PCL reads it: PCL 1.13's
// PCDReader trusts the header and reads out of bounds on files whose sizes or counts
// disagree (found by fuzzing; tests/fuzz_regressions/pcd). Every PCD reader in semesh
// calls this first.
#include <cstdint>
#include <stdexcept>
#include <string>

#include <pcl/io/pcd_io.h>

#include "semesh/errors.hpp"
#include "semesh/export.hpp"

namespace semesh {

/// Throws DataError naming the file and the inconsistency (unknown keyword, field lists
/// of different lengths, a size or type PCD does not have, POINTS not WIDTH x HEIGHT,
/// a body shorter than the header promises, ...).
/// Returns the number of points the file holds.
SEMESH_API std::uint64_t checkPcdFile(const std::string& path);

/// The same for a file's bytes held in memory.
SEMESH_API std::uint64_t checkPcdBytes(const std::string& bytes, const std::string& name);

/// checkPcdFile, then PCL's reader, whose own exceptions (its header parser throws on
/// some malformed numbers) become a DataError naming the file. For any cloud type
/// pcl::io::loadPCDFile takes (PCLPointCloud2, PointCloud<T>).
template <typename Cloud>
void loadPcdChecked(const std::string& path, Cloud& cloud) {
  if (checkPcdFile(path) == 0) {  // PCL's conversions index the first point of an empty cloud
    cloud = Cloud();
    return;
  }
  int rc = 0;
  try {
    rc = pcl::io::loadPCDFile(path, cloud);
  } catch (const std::exception& e) {
    throw DataError(path, std::string("PCL cannot read it: ") + e.what());
  }
  if (rc < 0) throw DataError(path, "PCL cannot read it as PCD");
}

}  // namespace semesh
