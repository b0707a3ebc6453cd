#pragma once
// The refined blocks of the finer level, indexed by direction from one scan's origin, so
// that each of the scan's rays finds the refined blocks it crosses without a map lookup:
// most rays cross none. Bins of one degree of azimuth and elevation; a block is entered in
// every bin its box may cover (widened by a bin, so the fast arctangent's error of a
// fifth of a degree cannot hide one), each bin's blocks nearest first.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "semesh/voxel_block_map.hpp"

namespace semesh::tsdf {

class RefinedBlocksByDirection {
 public:
  /// Indexes `refined` (block indices of `map`, the finer level) as seen from `origin`; a
  /// block's box is that of its voxels, on the map's (offset) lattice.
  void index(const SemanticMap& map, const std::vector<BlockIndex>& refined, const Eigen::Vector3d& origin);

  bool empty() const { return blocks_.empty(); }

  /// Calls fn(i, t_in, t_out) for every indexed block (refined[i] of index()) whose box the
  /// segment origin + t dir, t in [t0, t1], crosses (dir a unit vector), with the part
  /// inside it. Only reads: rays may be asked about from several threads at once.
  template <typename Fn>
  void forEachCrossing(const Eigen::Vector3d& dir, double t0, double t1, Fn&& fn) const {
    if (blocks_.empty() || !(t1 > t0)) return;
    const std::size_t bin = binOf(dir);
    const double r2 = 0.75 * block_size_ * block_size_;  // the block's circumscribed sphere
    for (std::uint32_t e = bin_start_[bin]; e < bin_start_[bin + 1]; ++e) {
      const std::uint32_t i = entries_[e];
      if (near_[i] > t1) break;  // this block and the rest of the bin lie beyond the segment
      // Most of a bin's blocks are off the ray: its sphere rules them out cheaply.
      const Eigen::Vector3d& to_centre = centre_[i];
      const double along = to_centre.dot(dir);
      if (to_centre.squaredNorm() - along * along > r2) continue;
      const BlockIndex& b = blocks_[i];
      const Eigen::Vector3d lo = b.cast<double>() * block_size_ + Eigen::Vector3d::Constant(lattice_offset_);
      double a = t0, z = t1;
      for (int k = 0; k < 3 && a < z; ++k) {
        if (dir[k] == 0) {
          if (origin_[k] < lo[k] || origin_[k] >= lo[k] + block_size_) z = a;
          continue;
        }
        double ta = (lo[k] - origin_[k]) / dir[k], tb = (lo[k] + block_size_ - origin_[k]) / dir[k];
        if (ta > tb) std::swap(ta, tb);
        a = std::max(a, ta);
        z = std::min(z, tb);
      }
      if (a < z) fn(i, a, z);
    }
  }

  const Eigen::Vector3d& origin() const { return origin_; }

 private:
  static constexpr int kAzimuthBins = 360, kElevationBins = 180;
  static std::size_t binOf(const Eigen::Vector3d& dir);

  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double block_size_ = 0, lattice_offset_ = 0;
  std::vector<BlockIndex> blocks_;
  std::vector<Eigen::Vector3d> centre_;   ///< per block, its centre relative to the origin
  std::vector<double> near_;              ///< per block, a lower bound of its distance from the origin
  std::vector<std::uint32_t> bin_start_;  ///< bin k holds entries_[bin_start_[k] .. bin_start_[k + 1])
  std::vector<std::uint32_t> entries_;    ///< indices into blocks_
};

}  // namespace semesh::tsdf
