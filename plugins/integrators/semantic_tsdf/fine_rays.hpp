#pragma once
// A scan's rays fused into the finer level's refined blocks (fine_level.hpp, step 1), on
// every thread of the stage and with the same result for any number of them. Where a ray
// crosses a refined block, the part in front of its band carves free space and the part
// within its band is fused as the coarse level fuses a band. The crossings are gathered
// first (in parallel, the map only read), bucketed by block in scan order, and then each
// block takes its own crossings, blocks side by side. A fine voxel belongs to one block,
// so no two threads write it, and each voxel takes its rays in scan order whatever the
// thread count: the map is that of fusing one ray after another.
//
// Walking only the crossings, with the block already in hand, is what keeps the finer
// level cheap: the walk of a whole band with a map lookup per block it enters, on one
// thread, cost as much as the coarse level's cast of every band.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "fusion_rules.hpp"
#include "semesh/point_types.hpp"
#include "semesh/voxel_block_map.hpp"

namespace semesh::tsdf {

/// A scan point in the world frame, ready to be fused into the finer level.
struct WorldRay {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();    ///< the hit
  Eigen::Vector3d dir = Eigen::Vector3d::Zero();  ///< unit, from the sensor
  double range = 0;
  float mu = 0;       ///< the band's truncation (eq. 3)
  float behind = 0;   ///< the band's extent behind the hit: mu, or less for a fine class
  float weight = 0;   ///< the observation's base weight
  bool drop_off = true;  ///< eq. 4a applies (the class table's drop_off)
  std::uint16_t label = kNoLabel;  ///< the point's label as it votes (the facing check applied)
};

/// The part of one ray inside one refined block's box: origin + t dir, t in [t_in, t_out].
struct BlockCrossing {
  std::uint32_t block = 0;  ///< index into the refined blocks
  std::uint32_t ray = 0;    ///< index into the scan's rays
  double t_in = 0, t_out = 0;
};

/// The voxel updates of one pass.
struct FineUpdates {
  std::int64_t free_space = 0, bands = 0;
};

int floorDivide(int v, int d);

/// The coarse block a fine block lies in (its lattice halves the coarse one: fine blocks
/// 2b and 2b + 1 on an axis make up coarse block b).
inline BlockIndex coarseOfFineBlock(const BlockIndex& f) {
  return BlockIndex(floorDivide(f.x(), 2), floorDivide(f.y(), 2), floorDivide(f.z(), 2));
}

/// Fuses every crossing into its block. `found` holds the crossings in chunks of rays in
/// scan order (chunk k: rays before those of chunk k + 1, each ray's crossings together).
/// `rules` apply to bands with the drop-off, `rules_without_drop_off` to the others and to
/// free space. The coarse blocks whose fine voxels changed go into `changed`.
FineUpdates fuseCrossings(SemanticMap& fine, const std::vector<BlockIndex>& refined, const std::vector<std::vector<BlockCrossing>>& found,
                          const std::vector<WorldRay>& rays, const Eigen::Vector3d& origin, const FusionParams& rules,
                          const FusionParams& rules_without_drop_off, BlockIndexSet& changed);

/// One crossing, both parts, into `block` (at `index`): see carveFreeSpace and
/// fuseBandInBlock. Adds its updates to `updates`.
void fuseCrossing(SemanticMap::Block& block, const BlockIndex& index, double voxel_size, double grid_offset,
                          const Eigen::Vector3d& origin, const WorldRay& ray, const BlockCrossing& c, const FusionParams& rules,
                          const FusionParams& rules_without_drop_off, FineUpdates& updates);

/// +mu into the fine voxels of `block` on origin + t ray.dir, t in [t_in, t_out], whose
/// centre lies in front of the band and within a quarter voxel of the ray. Returns the
/// updates.
std::int64_t carveFreeSpace(SemanticMap::Block& block, const BlockIndex& index, double voxel_size, double grid_offset,
                            const Eigen::Vector3d& origin, const WorldRay& ray, double t_in, double t_out, const FusionParams& rules);

/// The ray's band inside `block`: the voxels the segment origin + t ray.dir, t in [t_in,
/// t_out] clipped to [range - mu, range + mu], passes through (Amanatides-Woo), those whose
/// centre's projective distance phi lies in [-behind, mu] fused with it (eqs. 4a-4e).
/// Returns the updates.
std::int64_t fuseBandInBlock(SemanticMap::Block& block, const BlockIndex& index, double voxel_size, double grid_offset,
                      const Eigen::Vector3d& origin, const WorldRay& ray, double t_in, double t_out, const FusionParams& rules);

}  // namespace semesh::tsdf
