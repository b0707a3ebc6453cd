#pragma once
// Which blocks hold voxels of each map instance: merging two instances then rewrites only
// those blocks, not the whole map (on halls with many merges, whole-map rewrites would
// outweigh the integration).
#include <algorithm>
#include <cstdint>
#include <set>
#include <tuple>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "semesh/voxel_block_map.hpp"

namespace semesh::tsdf {

/// Sorts blocks into (x, y, z) order and drops repeats: the folding visits blocks in one
/// fixed order, so that its result does not depend on how the blocks were collected.
inline void sortUniqueBlocks(std::vector<BlockIndex>& blocks) {
  std::sort(blocks.begin(), blocks.end(), [](const BlockIndex& a, const BlockIndex& b) {
    return std::tie(a.x(), a.y(), a.z()) < std::tie(b.x(), b.y(), b.z());
  });
  blocks.erase(std::unique(blocks.begin(), blocks.end()), blocks.end());
}

class InstanceBlockIndex {
 public:
  /// Block b holds voxels of instance id (noting it again changes nothing).
  void note(std::uint16_t id, const BlockIndex& b) {
    const std::uint64_t key = static_cast<std::uint64_t>(id) << 48 | (spatialKey(b) & ((1ull << 48) - 1));
    if (seen_.insert(key).second) blocks_[id].push_back(b);
  }
  /// Every instance with a voxel in the block; returns the largest id (0: none).
  std::uint16_t noteBlock(const SemanticMap::Block& block) {
    std::set<std::uint16_t> ids;
    for (const SemanticVoxel& v : block.voxels)
      if (v.instance) ids.insert(v.instance);
    for (std::uint16_t id : ids) note(id, block.index);
    return ids.empty() ? 0 : *ids.rbegin();
  }
  /// The blocks noted for id, which the index forgets (the instance is merged away).
  std::vector<BlockIndex> take(std::uint16_t id) {
    auto it = blocks_.find(id);
    if (it == blocks_.end()) return {};
    std::vector<BlockIndex> out = std::move(it->second);
    blocks_.erase(it);
    return out;
  }

  /// Every block noted for some instance, once each, in (x, y, z) order.
  std::vector<BlockIndex> allBlocks() const {
    std::vector<BlockIndex> out;
    for (const auto& [id, list] : blocks_) out.insert(out.end(), list.begin(), list.end());
    sortUniqueBlocks(out);
    return out;
  }

 private:
  std::unordered_map<std::uint16_t, std::vector<BlockIndex>> blocks_;
  std::unordered_set<std::uint64_t> seen_;  ///< id << 48 | packed block
};

}  // namespace semesh::tsdf
