#pragma once
// semesh info on a folder recording (the `folder` source's layout or a KITTI sequence).
#include <string>

#include <nlohmann/json.hpp>

namespace semesh::cli {

/// Prints what the folder holds and returns it as JSON. Throws DataError for a folder that
/// is neither layout.
nlohmann::json folderInfo(const std::string& folder);

}  // namespace semesh::cli
