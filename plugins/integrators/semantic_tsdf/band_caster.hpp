#pragma once
// The hot loop: one point's truncation band walked voxel by voxel (Amanatides-Woo) inside
// the 3x3x3 blocks around the block its hit falls in.
//
// A band is at most 2 mu_max long with mu_max below one block edge, so every voxel it
// crosses lies in the 27 blocks around the hit block. The caller resolves those blocks
// once per hit block (no hash lookup per voxel) and owns them exclusively while casting,
// which is what lets hit blocks of one colour be cast in parallel.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include "fusion_rules.hpp"
#include "semesh/voxel_block_map.hpp"

namespace semesh::tsdf {

constexpr int kEdge = SemanticMap::kBlockEdge;
constexpr int kEdgeBits = 3;            ///< kEdge = 1 << kEdgeBits: voxel -> block by a shift
constexpr int kEdgeMask = kEdge - 1;    ///< voxel -> its coordinate within the block
static_assert(kEdge == 1 << kEdgeBits, "walkBand indexes voxels with shifts and masks");
constexpr int kNeighbourhoodSlots = 27;  ///< the 3 x 3 x 3 blocks around a hit block
constexpr int kCentreSlot = 13;          ///< the hit block itself: neighbourSlot(0, 0, 0)

/// A voxel's index within its block (VoxelBlock::linear of its in-block coordinates).
inline std::uint16_t localVoxelIndex(int x, int y, int z) {
  return static_cast<std::uint16_t>(SemanticMap::Block::linear(x & kEdgeMask, y & kEdgeMask, z & kEdgeMask));
}

/// The 27 blocks around a hit block (index (dx+1) + 3 (dy+1) + 9 (dz+1)); nullptr where
/// none is needed.
struct BlockNeighbourhood {
  BlockIndex centre = BlockIndex::Zero();
  std::array<SemanticMap::Block*, kNeighbourhoodSlots> blocks{};
  std::uint32_t touched = 0;     ///< bit per block: a voxel was written
  std::uint64_t updates = 0;     ///< voxel updates made
};

constexpr int neighbourSlot(int dx, int dy, int dz) { return (dx + 1) + 3 * (dy + 1) + 9 * (dz + 1); }
static_assert(neighbourSlot(0, 0, 0) == kCentreSlot);

/// Bits of the neighbourhood slots that the band from voxel va to voxel vb (global
/// indices) can touch: the blocks of the box spanned by its end voxels, a superset of the
/// blocks the walk enters.
inline std::uint32_t bandBlockMask(const Eigen::Vector3i& va, const Eigen::Vector3i& vb, const BlockIndex& centre) {
  const BlockIndex ba = SemanticMap::blockOf(va) - centre, bb = SemanticMap::blockOf(vb) - centre;
  const Eigen::Vector3i lo = ba.cwiseMin(bb), hi = ba.cwiseMax(bb);
  std::uint32_t mask = 0;
  for (int z = lo.z(); z <= hi.z(); ++z)
    for (int y = lo.y(); y <= hi.y(); ++y)
      for (int x = lo.x(); x <= hi.x(); ++x) mask |= 1u << neighbourSlot(x, y, z);
  return mask;
}

/// The voxels of one band and their projective distances, gathered (and prefetched) by
/// walkBand and fused later by fuseBand. Splitting the two lets the caller walk several
/// bands ahead of the one it fuses: the voxels are mostly not in cache (first touched
/// this scan), and one band's walk is shorter than the wait for them.
struct WalkedBand {
  static constexpr int kMaxVoxels = 96;
  int count = 0;
  SemanticVoxel* voxels[kMaxVoxels];
  double phis[kMaxVoxels];
};

/// Gathers the voxels of the band [p - mu dir, p + mu dir] of the point p (world) seen
/// along the unit direction dir whose centre's projective distance phi = (p - centre) .
/// dir lies within [-mu, mu] (positive in front), prefetching each.
inline void walkBand(BlockNeighbourhood& nb, double voxel_size, const Eigen::Vector3d& p, const Eigen::Vector3d& dir,
                     double mu, WalkedBand& band) {
  const Eigen::Vector3d a = p - mu * dir;
  const double inv = 1.0 / voxel_size, len = 2.0 * mu;
  const Eigen::Vector3i start = (a * inv).array().floor().cast<int>();
  const Eigen::Vector3i end = ((p + mu * dir) * inv).array().floor().cast<int>();
  // Voxel coordinates relative to the neighbourhood's corner block: 0..3 kEdge - 1.
  const Eigen::Vector3i origin = (nb.centre.array() - 1).matrix() * kEdge;
  Eigen::Vector3i v = start - origin;
  const Eigen::Vector3i last = end - origin;
  int step[3];
  double t_max[3], t_delta[3], dphi[3];
  for (int k = 0; k < 3; ++k) {
    const double d = dir[k];
    step[k] = d > 0 ? 1 : (d < 0 ? -1 : 0);
    const double boundary = (start[k] + (d > 0 ? 1 : 0)) * voxel_size;
    t_max[k] = d != 0 ? (boundary - a[k]) / d : INFINITY;
    t_delta[k] = d != 0 ? voxel_size / std::abs(d) : INFINITY;
    dphi[k] = voxel_size * std::abs(d);  // phi falls by this per step along axis k
  }
  const Eigen::Vector3d centre0 = (start.cast<double>().array() + 0.5).matrix() * voxel_size;
  double phi = (p - centre0).dot(dir);
  int count = 0;
  std::uint32_t touched = 0;
  int x = v.x(), y = v.y(), z = v.z();
  const int lx = last.x(), ly = last.y(), lz = last.z();
  const int max_steps = std::min(WalkedBand::kMaxVoxels - 1, 3 * (static_cast<int>(len * inv) + 2));
  for (int s = 0; s <= max_steps; ++s) {
    if (std::abs(phi) <= mu) {
      const int slot = (x >> kEdgeBits) + 3 * ((y >> kEdgeBits) + 3 * (z >> kEdgeBits));
      SemanticVoxel* vox = &nb.blocks[static_cast<std::size_t>(slot)]->voxels[localVoxelIndex(x, y, z)];
      __builtin_prefetch(vox, 1);
      band.voxels[count] = vox;
      band.phis[count] = phi;
      ++count;
      touched |= 1u << slot;
    }
    if (x == lx && y == ly && z == lz) break;
    const int k = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    if (t_max[k] > len + 1e-9) break;
    if (k == 0) x += step[0];
    else if (k == 1) y += step[1];
    else z += step[2];
    t_max[k] += t_delta[k];
    phi -= dphi[k];
  }
  band.count = count;
  nb.touched |= touched;
}

/// Fuses a walked band with base weight w and truncation mu into its voxels.
inline void fuseBand(BlockNeighbourhood& nb, const WalkedBand& band, double w, double mu, const FusionParams& rules) {
  for (int i = 0; i < band.count; ++i) fuse(band.voxels[i]->sdf, band.voxels[i]->weight, band.phis[i], w, mu, rules);
  nb.updates += static_cast<std::uint64_t>(band.count);
}

/// Casts bands kAhead walks ahead of their fusion: push() walks a band (prefetching its
/// voxels) and fuses the one walked kAhead pushes before; drain() fuses the rest. The
/// fusions keep the push order, so the result is that of casting one band at a time.
/// Walking ahead lets the walks' prefetches overlap with the fusions' waits for memory.
template <int kAhead>
class BandRing {
 public:
  void push(BlockNeighbourhood& nb, double voxel_size, const Eigen::Vector3d& p, const Eigen::Vector3d& dir, double mu, double w,
            const FusionParams& rules) {
    Slot& s = slots_[walked_ % kSlots];
    walkBand(nb, voxel_size, p, dir, mu, s.band);
    s.w = w;
    s.mu = mu;
    s.rules = &rules;
    if (++walked_ - fused_ > kAhead) fuseOldest(nb);
  }
  void drain(BlockNeighbourhood& nb) {
    while (fused_ < walked_) fuseOldest(nb);
    walked_ = fused_ = 0;
  }

 private:
  static constexpr unsigned kSlots = kAhead + 1;
  struct Slot {
    WalkedBand band;
    double w = 0, mu = 0;
    const FusionParams* rules = nullptr;
  };
  void fuseOldest(BlockNeighbourhood& nb) {
    const Slot& s = slots_[fused_++ % kSlots];
    fuseBand(nb, s.band, s.w, s.mu, *s.rules);
  }
  std::array<Slot, kSlots> slots_;
  unsigned walked_ = 0, fused_ = 0;
};

}  // namespace semesh::tsdf
