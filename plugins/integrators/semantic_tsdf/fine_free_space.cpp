#include "fine_free_space.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace semesh::tsdf {

int floorDivide(int v, int d) { return v >= 0 ? v / d : -((-v + d - 1) / d); }

std::int64_t carveFreeSegments(SemanticMap& fine, const std::vector<BlockIndex>& refined, const std::vector<std::vector<FreeSegment>>& found,
                               const std::vector<WorldRay>& rays, const Eigen::Vector3d& origin, const FusionParams& rules,
                               BlockIndexSet& changed) {
  // Bucketed by block (a counting sort, chunks in order): each block's segments in scan order.
  std::vector<std::uint32_t> start(refined.size() + 1, 0);
  for (const auto& chunk : found)
    for (const FreeSegment& s : chunk) ++start[s.block + 1];
  for (std::size_t b = 0; b < refined.size(); ++b) start[b + 1] += start[b];
  std::vector<FreeSegment> by_block(start.back());
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (const auto& chunk : found)
      for (const FreeSegment& s : chunk) by_block[fill[s.block]++] = s;
  }
  const double h = fine.voxelSize(), offset = fine.gridOffset();
  std::vector<std::uint8_t> updated(refined.size(), 0);
  std::atomic<std::int64_t> updates{0};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, refined.size(), 4), [&](const auto& range) {
    std::int64_t here = 0;
    for (std::size_t b = range.begin(); b != range.end(); ++b) {
      if (start[b] == start[b + 1]) continue;
      SemanticMap::Block* block = fine.find(refined[b]);  // a lookup only: no block is added meanwhile
      if (!block) continue;
      std::int64_t in_block = 0;
      for (std::uint32_t k = start[b]; k < start[b + 1]; ++k)
        in_block += carveSegment(*block, refined[b], h, offset, origin, rays[by_block[k].ray], by_block[k], rules);
      if (in_block) updated[b] = 1;
      here += in_block;
    }
    updates += here;
  });
  for (std::size_t b = 0; b < refined.size(); ++b)
    if (updated[b]) changed.insert(coarseOfFineBlock(refined[b]));
  return updates.load();
}

std::int64_t carveSegment(SemanticMap::Block& block, const BlockIndex& index, double voxel_size, double grid_offset,
                          const Eigen::Vector3d& origin, const WorldRay& ray, const FreeSegment& s, const FusionParams& rules) {
  // A ray that only grazes a voxel says little about its centre: carving every voxel a ray
  // touches eats into a post from every side (measured: its front moved 7 cm back). Within
  // a quarter voxel, measured in the centre's plane across the ray's main axis: such a disc
  // holds at most one centre of a plane, so the walk visits one candidate per plane.
  const Eigen::Vector3d& dir = ray.dir;
  const double h = voxel_size, offset = grid_offset, inv = 1.0 / h;
  const double near2 = 0.0625 * h * h;
  Eigen::Index m = 0;
  if (!(dir.cwiseAbs().maxCoeff(&m) > 0)) return 0;
  const double hit_along = (ray.p - origin).dot(dir);
  // Planes of centres x_m = (j + 0.5) h + offset crossed between t_in and t_out.
  const double m_in = origin[m] + s.t_in * dir[m], m_out = origin[m] + s.t_out * dir[m];
  const int step = dir[m] > 0 ? 1 : -1;
  const double first = (std::min(m_in, m_out) - offset) * inv - 0.5, last = (std::max(m_in, m_out) - offset) * inv - 0.5;
  const int j_lo = static_cast<int>(std::ceil(first)), j_hi = static_cast<int>(std::floor(last));
  if (j_lo > j_hi) return 0;
  const VoxelIndex lo = index * SemanticMap::kBlockEdge;
  std::int64_t updates = 0;
  // The ray's point in plane j, and its distance along the ray, kept up plane by plane.
  const int j0 = step > 0 ? j_lo : j_hi, planes = j_hi - j_lo + 1;
  const double dt = step * h / dir[m];
  double t = ((j0 + 0.5) * h + offset - origin[m]) / dir[m];
  Eigen::Vector3d q = origin + t * dir;
  const Eigen::Vector3d dq = dt * dir;
  for (int n = 0; n < planes; ++n, t += dt, q += dq) {
    Eigen::Vector3i v;
    double off_ray = 0;
    for (int k = 0; k < 3; ++k) {
      if (k == m) continue;
      v[k] = static_cast<int>(std::floor((q[k] - offset) * inv));  // the centre nearest q on axis k
      const double d = q[k] - ((v[k] + 0.5) * h + offset);
      off_ray += d * d;
    }
    if (off_ray > near2 || !(hit_along - t > s.mu)) continue;
    v[m] = j0 + n * step;
    // A centre the rounding puts just across the block's face belongs to the next block:
    // this block writes only its own voxels (that is what lets blocks run side by side).
    const Eigen::Vector3i l = v - lo;
    if ((l.array() < 0).any() || (l.array() >= SemanticMap::kBlockEdge).any()) continue;
    SemanticVoxel& target = block.at(l.x(), l.y(), l.z());
    fuse(target.sdf, target.weight, s.mu, s.weight, s.mu, rules);
    ++updates;
  }
  return updates;
}

}  // namespace semesh::tsdf
