#pragma once
// Two maps hold the same blocks with the same voxels, bit for bit (the determinism and
// equivalence tests of the integrator's levels).
#include <cstring>

#include "semesh/voxel_block_map.hpp"

namespace semesh::test {

inline bool sameVoxels(const SemanticMap& a, const SemanticMap& b) {
  if (a.blockCount() != b.blockCount()) return false;
  bool same = true;
  a.forEachBlock([&](const SemanticMap::Block& blk) {
    const SemanticMap::Block* other = b.find(blk.index);
    same = same && other && std::memcmp(blk.voxels.data(), other->voxels.data(), sizeof(blk.voxels)) == 0;
  });
  return same;
}

}  // namespace semesh::test
