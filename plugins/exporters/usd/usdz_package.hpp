#pragma once
// USDZ packaging: an uncompressed zip whose every file's data starts at a multiple of 64
// bytes (the USDZ rule, so readers can map the layer in place).
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace semesh::usd {

/// Writes `files` (archive name, contents: not copied) as a .usdz at `path`; the first
/// file is the root layer. Throws DataError naming the path when it cannot be written.
void writeUsdz(const std::string& path, const std::vector<std::pair<std::string, std::string_view>>& files);

}  // namespace semesh::usd
