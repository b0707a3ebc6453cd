#include "fine_rays.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace semesh::tsdf {

namespace {
constexpr int kEdge = SemanticMap::kBlockEdge;
}  // namespace

int floorDivide(int v, int d) { return v >= 0 ? v / d : -((-v + d - 1) / d); }

FineUpdates fuseCrossings(SemanticMap& fine, const std::vector<BlockIndex>& refined, const std::vector<std::vector<BlockCrossing>>& found,
                          const std::vector<WorldRay>& rays, const Eigen::Vector3d& origin, const FusionParams& rules,
                          const FusionParams& rules_without_drop_off, BlockIndexSet& changed) {
  // Bucketed by block (a counting sort, chunks in order): each block's crossings in scan order.
  std::vector<std::uint32_t> start(refined.size() + 1, 0);
  for (const auto& chunk : found)
    for (const BlockCrossing& c : chunk) ++start[c.block + 1];
  for (std::size_t b = 0; b < refined.size(); ++b) start[b + 1] += start[b];
  std::vector<BlockCrossing> by_block(start.back());
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (const auto& chunk : found)
      for (const BlockCrossing& c : chunk) by_block[fill[c.block]++] = c;
  }
  const double h = fine.voxelSize(), offset = fine.gridOffset();
  std::vector<std::uint8_t> updated(refined.size(), 0);
  std::atomic<std::int64_t> free_space{0}, bands{0};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, refined.size(), 4), [&](const auto& range) {
    FineUpdates here;
    for (std::size_t b = range.begin(); b != range.end(); ++b) {
      if (start[b] == start[b + 1]) continue;
      SemanticMap::Block* block = fine.find(refined[b]);  // a lookup only: no block is added meanwhile
      if (!block) continue;
      FineUpdates in_block;
      for (std::uint32_t k = start[b]; k < start[b + 1]; ++k)
        fuseCrossing(*block, refined[b], h, offset, origin, rays[by_block[k].ray], by_block[k], rules, rules_without_drop_off, in_block);
      if (in_block.free_space + in_block.bands) updated[b] = 1;
      here.free_space += in_block.free_space;
      here.bands += in_block.bands;
    }
    free_space += here.free_space;
    bands += here.bands;
  });
  for (std::size_t b = 0; b < refined.size(); ++b)
    if (updated[b]) changed.insert(coarseOfFineBlock(refined[b]));
  return {free_space.load(), bands.load()};
}

void fuseCrossing(SemanticMap::Block& block, const BlockIndex& index, double voxel_size, double grid_offset, const Eigen::Vector3d& origin,
                  const WorldRay& ray, const BlockCrossing& c, const FusionParams& rules, const FusionParams& rules_without_drop_off,
                  FineUpdates& updates) {
  // The two parts are disjoint: free space keeps to centres more than mu in front of the hit.
  const double free_end = std::min(c.t_out, ray.range - ray.mu);
  if (free_end > c.t_in) updates.free_space += carveFreeSpace(block, index, voxel_size, grid_offset, origin, ray, c.t_in, free_end, rules);
  updates.bands += fuseBandInBlock(block, index, voxel_size, grid_offset, origin, ray, c.t_in, c.t_out,
                                   ray.drop_off ? rules : rules_without_drop_off);
}

std::int64_t carveFreeSpace(SemanticMap::Block& block, const BlockIndex& index, double voxel_size, double grid_offset,
                            const Eigen::Vector3d& origin, const WorldRay& ray, double t_in, double t_out, const FusionParams& rules) {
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
  const double m_in = origin[m] + t_in * dir[m], m_out = origin[m] + t_out * dir[m];
  const int step = dir[m] > 0 ? 1 : -1;
  const double first = (std::min(m_in, m_out) - offset) * inv - 0.5, last = (std::max(m_in, m_out) - offset) * inv - 0.5;
  const int j_lo = static_cast<int>(std::ceil(first)), j_hi = static_cast<int>(std::floor(last));
  if (j_lo > j_hi) return 0;
  const VoxelIndex lo = index * kEdge;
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
    if (off_ray > near2 || !(hit_along - t > ray.mu)) continue;
    v[m] = j0 + n * step;
    // A centre the rounding puts just across the block's face belongs to the next block:
    // this block writes only its own voxels (that is what lets blocks run side by side).
    const Eigen::Vector3i l = v - lo;
    if ((l.array() < 0).any() || (l.array() >= kEdge).any()) continue;
    SemanticVoxel& target = block.at(l.x(), l.y(), l.z());
    fuse(target.sdf, target.weight, ray.mu, ray.weight, ray.mu, rules);
    ++updates;
  }
  return updates;
}

std::int64_t fuseBandInBlock(SemanticMap::Block& block, const BlockIndex& index, double voxel_size, double grid_offset,
                             const Eigen::Vector3d& origin, const WorldRay& ray, double t_in, double t_out, const FusionParams& rules) {
  const double mu = ray.mu;
  const double ta = std::max(t_in, ray.range - mu), tb = std::min(t_out, ray.range + mu);
  if (!(tb > ta)) return 0;
  // Amanatides-Woo over [ta, tb], as the coarse level walks a band, but only inside this
  // block: t_max is the length from a at which the walk next crosses a voxel face on each
  // axis, t_delta the length between faces, and phi = (p - centre) . dir falls by
  // voxel * |dir_k| with each step along axis k.
  const Eigen::Vector3d& dir = ray.dir;
  const double h = voxel_size, inv = 1.0 / h, length = tb - ta;
  const Eigen::Vector3d a = origin + ta * dir;
  const VoxelIndex lo = index * kEdge;
  // a lies on the block's box, or within rounding of it: start in the block's voxel there.
  VoxelIndex v = ((a.array() - grid_offset) * inv).floor().cast<int>();
  for (int k = 0; k < 3; ++k) v[k] = std::clamp(v[k], lo[k], lo[k] + kEdge - 1);
  int step[3];
  double t_max[3], t_delta[3], dphi[3];
  for (int k = 0; k < 3; ++k) {
    const double d = dir[k];
    step[k] = d > 0 ? 1 : (d < 0 ? -1 : 0);
    const double face = (v[k] + (d > 0 ? 1 : 0)) * h + grid_offset;
    t_max[k] = d != 0 ? (face - a[k]) / d : INFINITY;
    t_delta[k] = d != 0 ? h / std::abs(d) : INFINITY;
    dphi[k] = h * std::abs(d);
  }
  double phi = (ray.p - ((v.cast<double>().array() + 0.5) * h + grid_offset).matrix()).dot(dir);
  std::int64_t fused = 0;
  for (int s = 0; s < 3 * kEdge; ++s) {  // a segment crosses at most 3 kEdge - 2 voxels of a block
    if (phi <= mu && phi >= -ray.behind) {
      const Eigen::Vector3i l = v - lo;
      SemanticVoxel& target = block.at(l.x(), l.y(), l.z());
      fuse(target.sdf, target.weight, phi, ray.weight, mu, rules);  // eqs. 4a-4e
      ++fused;
    }
    const int k = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    if (t_max[k] > length + 1e-9) break;
    v[k] += step[k];
    if (v[k] < lo[k] || v[k] >= lo[k] + kEdge) break;  // out of the block: the next block's crossing goes on
    t_max[k] += t_delta[k];
    phi -= dphi[k];
  }
  return fused;
}

}  // namespace semesh::tsdf
