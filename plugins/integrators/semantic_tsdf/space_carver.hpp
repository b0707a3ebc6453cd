#pragma once
// Optional space carving (`space_carving: true`): the free space between the sensor and
// the start of each band is fused as +mu, which clears surfaces that have moved away.
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "fusion_rules.hpp"
#include "scan_partition.hpp"
#include "semesh/voxel_block_map.hpp"

namespace semesh::tsdf {

/// Walks the ray from `origin` to the start of the band of every point marked `carve`
/// (one per hit voxel) and fuses +mu into the voxels whose projective distance is beyond
/// the band, in blocks that already exist (carving never allocates: free space far from
/// any surface needs no storage). Serial, in scan order, so deterministic. Returns the
/// number of voxel updates; the blocks it touched join `changed`.
inline std::int64_t carveFreeSpace(SemanticMap& map, const std::vector<PreparedPoint>& points, const Eigen::Vector3d& origin,
                                   const FusionParams& rules, BlockIndexSet& changed) {
  const double voxel = map.voxelSize(), inv = 1.0 / voxel;
  SemanticMap::Block* block = nullptr;
  BlockIndex block_index(INT32_MIN, INT32_MIN, INT32_MIN);
  std::int64_t updates = 0;
  for (const PreparedPoint& P : points) {
    if (!P.valid || !P.carve) continue;
    const double len = (P.p - origin).norm() - P.mu;
    if (!(len > 0)) continue;
    Eigen::Vector3i v = (origin * inv).array().floor().cast<int>();
    const Eigen::Vector3i last = ((origin + len * P.dir) * inv).array().floor().cast<int>();
    int step[3];
    double t_max[3], t_delta[3];
    for (int k = 0; k < 3; ++k) {
      const double d = P.dir[k];
      step[k] = d > 0 ? 1 : (d < 0 ? -1 : 0);
      t_max[k] = d != 0 ? ((v[k] + (d > 0 ? 1 : 0)) * voxel - origin[k]) / d : INFINITY;
      t_delta[k] = d != 0 ? voxel / std::abs(d) : INFINITY;
    }
    for (int s = 0; s < 1000000; ++s) {
      const Eigen::Vector3d c = map.voxelCenter(v);
      const double phi = (P.p - c).dot(P.dir);
      if (phi > P.mu) {
        const BlockIndex bi = SemanticMap::blockOf(v);
        if (bi != block_index) {
          block = map.find(bi);
          block_index = bi;
          if (block) changed.insert(bi);
        }
        if (block) {
          const Eigen::Vector3i l = SemanticMap::localOf(v);
          SemanticVoxel& vox = block->at(l.x(), l.y(), l.z());
          fuse(vox.sdf, vox.weight, P.mu, P.weight, P.mu, rules);
          ++updates;
        }
      }
      if (v == last) break;
      const int k = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
      if (t_max[k] > len) break;
      v[k] += step[k];
      t_max[k] += t_delta[k];
    }
  }
  return updates;
}

}  // namespace semesh::tsdf
