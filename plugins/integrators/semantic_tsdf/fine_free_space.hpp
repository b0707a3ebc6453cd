#pragma once
// The finer level's free-space carving (fine_level.hpp, step 1), on every thread of the
// stage and with the same result for any number of them. The rays' free segments inside
// refined blocks are gathered first (in parallel, the map only read), bucketed by block in
// scan order, and then each block is carved by its own segments, blocks side by side. A
// fine voxel belongs to one block, so no two threads write it, and each voxel takes its
// rays in scan order whatever the thread count: the serial order, so the map is the
// serial carving's.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "fusion_rules.hpp"
#include "semesh/voxel_block_map.hpp"

namespace semesh::tsdf {

/// A scan point in the world frame: its hit, the unit direction from the sensor and range.
struct WorldRay {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector3d dir = Eigen::Vector3d::Zero();
  double range = 0;
};

/// The part of one ray inside one refined block that lies in front of the ray's band.
struct FreeSegment {
  std::uint32_t block = 0;  ///< index into the refined blocks
  std::uint32_t ray = 0;    ///< index into the scan's rays
  double t_in = 0, t_out = 0;
  float mu = 0, weight = 0;
};

int floorDivide(int v, int d);

/// The coarse block a fine block lies in (its lattice halves the coarse one: fine blocks
/// 2b and 2b + 1 on an axis make up coarse block b).
inline BlockIndex coarseOfFineBlock(const BlockIndex& f) {
  return BlockIndex(floorDivide(f.x(), 2), floorDivide(f.y(), 2), floorDivide(f.z(), 2));
}

/// Carves every segment into its block. `found` holds the segments in chunks of rays in
/// scan order (chunk k: rays before those of chunk k + 1, each ray's segments together).
/// Returns the voxel updates; the coarse blocks whose fine voxels changed go into `changed`.
std::int64_t carveFreeSegments(SemanticMap& fine, const std::vector<BlockIndex>& refined, const std::vector<std::vector<FreeSegment>>& found,
                               const std::vector<WorldRay>& rays, const Eigen::Vector3d& origin, const FusionParams& rules,
                               BlockIndexSet& changed);

/// +mu into the fine voxels of `block` (at `index`) on origin + t ray.dir, t in
/// [s.t_in, s.t_out], whose centre lies in front of the band and within a quarter voxel of
/// the ray. Returns the updates.
std::int64_t carveSegment(SemanticMap::Block& block, const BlockIndex& index, double voxel_size, double grid_offset,
                          const Eigen::Vector3d& origin, const WorldRay& ray, const FreeSegment& s, const FusionParams& rules);

}  // namespace semesh::tsdf
