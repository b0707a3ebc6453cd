#pragma once
// The map file (`.smap`): a saved SemanticMap that `semesh run --load-map` continues and
// `semesh remesh` meshes again. docs/formats.md describes the layout; in short: a header
// with its own CRC-32, one record per block (index, 512 voxels, CRC-32), and a trailer
// repeating the block count, so a truncated or corrupted file is detected and named.
#include <cstdint>
#include <string>

#include "semesh/export.hpp"
#include "semesh/voxel_block_map.hpp"

namespace semesh {

/// 1: one level; 2: the finer level's blocks follow the coarse ones (written only for maps
/// that have one, so maps without it stay readable by builds that know only version 1).
constexpr std::uint32_t kMapFormatVersion = 2;

/// What the header says besides the voxel size.
struct MapFileInfo {
  double voxel_size = 0;
  std::uint64_t blocks = 0;
  std::uint64_t fine_blocks = 0;    ///< blocks of the finer level (format 2)
  std::uint64_t scans = 0;          ///< scans integrated into it so far
  std::string classes = "ade20k";  ///< the class table the labels refer to ("ade20k" or a file)
  std::string written_by;           ///< "semesh 0.1.0"
};

/// Writes the map to `path` (through a temporary file renamed at the end, so an
/// interrupted save leaves the previous file intact). Blocks in a fixed order: the same
/// map gives the same bytes. Throws DataError naming the path.
SEMESH_API void saveMap(const SemanticMap& map, const MapFileInfo& info, const std::string& path);

/// Reads a map file; throws DataError naming the file and what is wrong with it (not a
/// map, another format version, truncated after N of M blocks, block K fails its
/// checksum, ...). Nothing is returned from a file that is not whole.
SEMESH_API SemanticMap loadMap(const std::string& path, MapFileInfo* info = nullptr);

/// Parses a map file held in memory (the same checks; `name` is used in errors).
SEMESH_API SemanticMap parseMap(const std::string& bytes, const std::string& name, MapFileInfo* info = nullptr);

}  // namespace semesh
