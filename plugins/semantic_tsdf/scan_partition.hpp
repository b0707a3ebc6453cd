#pragma once
// A scan's valid points, grouped by the block their hit falls in, and the 27-colouring of
// those hit blocks that makes parallel casting race-free and deterministic.
//
// Two hit blocks of one colour are at least three blocks apart along some axis, so their
// 3x3x3 neighbourhoods (everything their bands can touch) are disjoint. Colours run one
// after another; inside a hit block, points run in scan order. Every voxel therefore sees
// the same updates in the same order whatever the number of threads.
#include <array>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>

#include "band_caster.hpp"

namespace semesh::tsdf {

/// One valid point of the scan, in the world frame.
struct PreparedPoint {
  Eigen::Vector3d p;    ///< hit [m]
  Eigen::Vector3d dir;  ///< unit ray from the sensor origin
  float range = 0;      ///< [m]
  float weight = 0;     ///< base weight (before eqs. 4a-4c)
  float mu = 0;         ///< truncation, eq. 3
  float score = 0;      ///< mask score
  std::uint16_t label = 0xFFFF;
  std::uint16_t local = 0;          ///< hit voxel's linear index in its block
  std::uint32_t segment = 0;        ///< compact segment index + 1 (0: none)
  std::uint16_t seen_instance = 0;  ///< map instance at the hit voxel before this scan
  std::uint16_t instance = 0;       ///< map instance assigned to the point's segment
  Eigen::Vector3i voxel;            ///< hit voxel, global index
  bool valid = false;               ///< finite and within [min_range, max_range]
  bool cast = false;                ///< casts its band (strategy), along p, dir, weight
  bool carve = false;               ///< casts the free-space ray (one per hit voxel)
  bool drop_off = true;             ///< eq. 4a behind this point's surface (its class's rule)
};

/// A hit block: the points whose hit falls in it and the blocks their bands reach.
struct HitBlockGroup {
  BlockIndex index = BlockIndex::Zero();
  std::uint32_t begin = 0, end = 0;  ///< range in ScanPartition::order
  std::uint32_t needed = 0;          ///< neighbourhood slots the bands may touch
  BlockNeighbourhood nb;
  std::uint64_t skipped_rays = 0;    ///< `fast`: rays not cast
  /// Map instances given to voxels of this hit block this scan (for the instance -> blocks
  /// index that makes merges cheap); `instances_overflow` when more than fit.
  std::array<std::uint16_t, 8> instances_set{};
  int instances_count = 0;
  bool instances_overflow = false;
  void noteInstance(std::uint16_t id) {
    for (int i = 0; i < instances_count; ++i)
      if (instances_set[static_cast<std::size_t>(i)] == id) return;
    if (instances_count == static_cast<int>(instances_set.size())) instances_overflow = true;
    else instances_set[static_cast<std::size_t>(instances_count++)] = id;
  }
};

inline int colourOf(const BlockIndex& b) {
  auto m3 = [](int v) { return ((v % 3) + 3) % 3; };
  return m3(b.x()) + 3 * m3(b.y()) + 9 * m3(b.z());
}

class ScanPartition {
 public:
  /// Groups points by hit block; `order` lists point indices group by group, each group in
  /// scan order (a counting sort, so grouping costs one hash lookup per block change).
  /// Planning later sorts each group by hit voxel, stably.
  void build(const std::vector<PreparedPoint>& pts) {
    groups.clear();
    // Open addressing (packed block index -> group): at most one group per 8 points.
    std::size_t cap = 1024;
    while (cap < pts.size() / 2) cap *= 2;
    keys_.assign(cap, kEmpty);
    values_.resize(cap);
    const std::size_t mask = cap - 1;
    group_of_.resize(pts.size());
    BlockIndex last(INT32_MIN, INT32_MIN, INT32_MIN);
    std::uint32_t last_group = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      if (!pts[i].valid) continue;
      const BlockIndex b = SemanticMap::blockOf(pts[i].voxel);
      if (b != last) {
        const std::uint64_t key = FlatBlockTable<SemanticMap::Block>::pack(b);
        std::size_t h = static_cast<std::size_t>(mixBits(key)) & mask;
        while (keys_[h] != kEmpty && keys_[h] != key) h = (h + 1) & mask;
        if (keys_[h] == kEmpty) {
          if (groups.size() * 2 >= cap) throw std::logic_error("scan partition table full");
          keys_[h] = key;
          values_[h] = static_cast<std::uint32_t>(groups.size());
          groups.emplace_back();
          groups.back().index = b;
          groups.back().nb.centre = b;
        }
        last = b;
        last_group = values_[h];
      }
      group_of_[i] = last_group;
      ++groups[last_group].end;  // a count for now
    }
    std::uint32_t offset = 0;
    for (HitBlockGroup& g : groups) {
      const std::uint32_t n = g.end;
      g.begin = g.end = offset;
      offset += n;
    }
    order.resize(offset);
    for (std::size_t i = 0; i < pts.size(); ++i)
      if (pts[i].valid) order[groups[group_of_[i]].end++] = static_cast<std::uint32_t>(i);
    for (auto& c : by_colour) c.clear();
    for (std::uint32_t g = 0; g < groups.size(); ++g) by_colour[static_cast<std::size_t>(colourOf(groups[g].index))].push_back(g);
  }

  std::vector<HitBlockGroup> groups;
  std::vector<std::uint32_t> order;
  std::array<std::vector<std::uint32_t>, 27> by_colour;

 private:
  static constexpr std::uint64_t kEmpty = ~0ull;
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> values_;
  std::vector<std::uint32_t> group_of_;
};

}  // namespace semesh::tsdf
