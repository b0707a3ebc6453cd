#pragma once
// semesh info on a folder recording (the `folder` source's layout or a KITTI sequence).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "semesh/time.hpp"

namespace semesh::cli {

/// Prints what the folder holds and returns it as JSON. Throws DataError for a folder that
/// is neither layout.
nlohmann::json folderInfo(const std::string& folder);

/// The scans' stamps as the folder source gives them (KITTI: times.txt; else
/// lidar/timestamps.txt or the file names).
std::vector<Timestamp> folderScanStamps(const std::string& folder);

}  // namespace semesh::cli
