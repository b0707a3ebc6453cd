#pragma once
// Class-adaptive resolution: the map's finer level (half the voxel edge, VoxelBlockMap::
// fine()), where the fused labels say a surface is of a class finer than the voxel.
//
// Per scan, after the coarse level has fused it:
//   1. where a ray crosses a refined block (refined_blocks_by_direction.hpp finds them),
//      the part in front of its band fuses +mu into the fine voxels near it, as space
//      carving does: the rays that pass beside a post say the space there is empty, which
//      the coarse start of a refined block does not. The part within its band is fused
//      with the same equations as on the coarse level (the truncation in metres, because it
//      follows the sensor's noise, not the voxel), and the hit's label votes there. Only
//      refined blocks are written, each by one thread (fine_rays.hpp);
//   2. a point whose class asks for the fine resolution (the class table's
//      `resolution: fine`) and whose coarse hit voxel the map already gives such a class,
//      with enough weight and near its surface, refines the fine blocks (a coarse block
//      holds eight) within a coarse voxel of it. A new
//      refined block starts from the coarse level, interpolated (trilinearly, its lattice
//      contains the coarse one) with its weight capped, so no scan is integrated again and
//      the next scans' detail soon outweighs the start.
// Only the geometry and the class votes live on both levels; map instances and the
// uncertainty scores stay on the coarse level, and the mesher reads a fine sample's from
// the coarse voxel it lies in.
#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "fine_rays.hpp"
#include "refined_blocks_by_direction.hpp"
#include "reference_integration.hpp"
#include "semesh/point_types.hpp"
#include "semesh/report.hpp"
#include "semesh/voxel_block_map.hpp"

namespace semesh::tsdf {

struct FineLevelParams {
  bool enabled = false;
  std::vector<std::uint8_t> fine_by_label;  ///< by label id: the class asks for the fine level
  float min_weight = 2.0f;    ///< a coarse voxel's weight before its class may refine it
  float surface_voxels = 1.0f;  ///< |sdf| within this many coarse voxels: on the surface
  float prior_weight = 1.0f;  ///< a new fine voxel's weight is at most this
  float behind_voxels = 2.0f;  ///< fine voxels a fine-class band reaches behind its hit
  /// Refinement stops where both levels' blocks together would pass this (three quarters of
  /// the memory budget: the coarse level must still grow where the sensor goes next).
  std::size_t max_blocks = 0;
};

class FineLevel {
 public:
  FineLevel() = default;
  FineLevel(const FineLevelParams& params, const TsdfSettings& settings) : p_(params), settings_(settings) {}

  bool enabled() const { return p_.enabled; }

  /// Steps 1 and 2 for one scan (points in frame L, T_W_L its pose); coarse blocks whose
  /// fine voxels changed go into `changed`. Step 1's carving uses the calling task arena's
  /// threads (fine_rays.hpp); the result does not depend on their number.
  void integrate(const LabelledCloud& points_L, const Eigen::Isometry3d& T_W_L, SemanticMap& map, BlockIndexSet& changed,
                 RunReport* report);

 private:
  /// Makes fine block fb from the coarse level; false when over budget.
  bool refine(SemanticMap& map, const BlockIndex& fb);
  /// The ray's truncation, reach behind the hit, weight and drop-off, as the coarse level's;
  /// `hit` is the finer level's voxel at the hit, if it has one there.
  void prepare(const LabelledPoint& q, const SemanticVoxel* hit, double fine_voxel, const Eigen::Vector3d& origin, WorldRay& ray) const;
  /// The point's label as it votes: none without semantics or where the facing check rules it out.
  std::uint16_t pointLabel(const LabelledPoint& q, const Eigen::Vector3d& p, const Eigen::Vector3d& origin) const;
  /// The label votes of the points whose bands reached a refined block, into their hit
  /// voxels there; returns how many points reached one.
  std::int64_t voteHits(const LabelledCloud& points_L, const std::vector<WorldRay>& rays, const std::vector<std::uint8_t>& reaches,
                        SemanticMap& fine, BlockIndexSet& changed) const;

  FineLevelParams p_;
  TsdfSettings settings_;
  RefinedBlocksByDirection by_direction_;
};

}  // namespace semesh::tsdf
