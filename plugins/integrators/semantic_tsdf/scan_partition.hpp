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
#include <vector>

#include <Eigen/Core>

#include "band_caster.hpp"
#include "semesh/util/grouped_points.hpp"
#include "semesh/util/block_bucketing.hpp"
#include "semesh/stages.hpp"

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
  /// Groups the valid points by hit block; `order` lists point indices group by group,
  /// groups in order of first appearance, each in scan order (semesh/block_bucketing.hpp:
  /// in parallel, the same result for any thread count). Planning later sorts each group
  /// by hit voxel, stably. Runs in the calling thread's task arena.
  /// `hit_voxels`: each point's hit voxel, BlockBucketing::kNoVoxel for points left out
  /// (a compact copy written by the prepare phase, so that the grouping does not stream
  /// the 88-byte prepared points through the cache).
  void build(const std::vector<VoxelIndex>& hit_voxels) {
    bucketing_.build(
        hit_voxels.size(), [&](std::size_t i) { return hit_voxels[i]; },
        [](std::size_t i, const VoxelIndex&) { return static_cast<std::uint32_t>(i); }, order);
    const std::size_t n = bucketing_.blocks.size();
    groups.assign(n, HitBlockGroup{});
    for (std::size_t g = 0; g < n; ++g) {
      groups[g].index = groups[g].nb.centre = bucketing_.blocks[g];
      groups[g].begin = bucketing_.start[g];
      groups[g].end = bucketing_.start[g + 1];
    }
    for (auto& c : by_colour) c.clear();
    for (std::uint32_t g = 0; g < groups.size(); ++g) by_colour[static_cast<std::size_t>(colourOf(groups[g].index))].push_back(g);
  }

  /// The groups' blocks and bounds in `out`, with room for one point per entry of `order`
  /// (the points themselves are written while each group is planned).
  void layOutGroups(GroupedScanPoints& out) const {
    out.blocks.resize(groups.size());
    out.starts.resize(groups.size() + 1);
    for (std::size_t g = 0; g < groups.size(); ++g) {
      out.blocks[g] = groups[g].index;
      out.starts[g] = groups[g].begin;
    }
    out.starts.back() = static_cast<std::uint32_t>(order.size());
    out.points.resize(order.size());
  }

  std::vector<HitBlockGroup> groups;
  std::vector<std::uint32_t> order;
  std::array<std::vector<std::uint32_t>, 27> by_colour;

 private:
  BlockBucketing bucketing_;
};

}  // namespace semesh::tsdf
