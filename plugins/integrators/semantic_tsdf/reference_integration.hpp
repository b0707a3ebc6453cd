#pragma once
// The label-aware TSDF of one scan, written to be read: the paper's equations in the order
// they apply, one point after another, on one thread, with a map lookup per voxel.
// `strategy: reference` runs it; the tests hold the optimised strategies against it voxel
// by voxel. What it leaves out, because it is bookkeeping around the equations rather than
// the equations: map instances (the voxels' `instance` stays as it was), space carving and
// the memory budget.
//
// Per scan:
//   1. each point: its range r, its world position p and ray direction, its weight;
//   2. each point, against the map as it was before this scan: the label at its hit voxel
//      (the voxel's own, else the point's), and from it the truncation mu (eq. 3) and
//      whether the behind-surface drop-off applies (the class table's drop_off);
//   3. each point: the voxels its ray crosses within [-mu, mu] of the hit (Amanatides-Woo),
//      each fused with its projective distance phi (eqs. 4a-4e);
//   4. each hit voxel: a majority vote of its labelled points, whose mean range gives one
//      log-normal increment (eq. 2) to the winner in the voxel's label histogram.
#include <cstdint>
#include <functional>
#include <map>
#include <vector>

#include <Eigen/Geometry>

#include "facing_check.hpp"
#include "fusion_rules.hpp"
#include "label_histogram.hpp"
#include "semesh/point_types.hpp"
#include "semesh/report.hpp"
#include "semesh/voxel_block_map.hpp"

namespace semesh::tsdf {

/// The integrator's settings, as its parameters give them (semantic_tsdf's README).
struct TsdfSettings {
  double voxel = 0.1;
  double mu0 = 0.3, mu_min = 0.1, mu_max = 0.6;  ///< truncations [m]
  double min_range = 0.3, max_range = 100;        ///< points outside are skipped
  bool semantics = true, dynamic_truncation = true, use_scores = true;
  int weighting = 0;  ///< 0 constant, 1 1 / z^2 (sensor z), 2 1 / r^2
  FusionParams rules, rules_without_drop_off;
  std::vector<double> range_edges, range_multipliers;  ///< f_range
  ConfidenceTable confidence;                          ///< eq. 2's increment eta(r)
  std::vector<float> f_label;                          ///< truncation multiplier by label id
  std::vector<std::uint8_t> drop_off_by_label;         ///< eq. 4a applies, by label id
  LabelRule label_rule;                                ///< the label a histogram gives its voxel
  FacingCheck facing;                                  ///< labels the sensor's height rules out
};

class ReferenceIntegration {
 public:
  /// `admit`, when given, names the voxels the scan may change, block by block (it is asked
  /// once per block a band enters: the finer level fuses only into refined blocks); the
  /// voxel size and lattice are the map's.
  explicit ReferenceIntegration(const TsdfSettings& settings, std::function<bool(const VoxelIndex&)> admit = {})
      : s_(settings), admit_(std::move(admit)) {}

  /// Bands of rays whose hit carries a class flagged in `by_label` reach only `behind`
  /// metres behind the hit (at most mu): the finer level's thin structures have nothing
  /// solid further back. Off unless set.
  void limitBehind(const std::vector<std::uint8_t>* by_label, float behind) {
    behind_by_label_ = by_label;
    behind_ = behind;
  }

  /// Fuses one scan (points in frame L, T_W_L its pose) into `map`; every block a voxel
  /// of it was fused into goes into `changed`. Counts into `report` when given.
  void integrate(const LabelledCloud& points_L, const Eigen::Isometry3d& T_W_L, SemanticMap& map, BlockIndexSet& changed,
                 RunReport* report) const;

 private:
  /// One point, ready to be fused (steps 1 and 2).
  struct Ray {
    Eigen::Vector3d p, dir;  ///< hit and unit direction from the sensor, world frame
    float range = 0, weight = 1, mu = 0, score = 1;
    float behind = 0;  ///< the band's extent behind the hit: mu, or less (limitBehind)
    std::uint16_t label = kNoLabel;
    bool drop_off = true;
  };

  bool prepare(const LabelledPoint& q, const Eigen::Isometry3d& T_W_L, const SemanticMap& map, Ray& ray) const;
  /// Step 3 for one ray; returns the number of voxels fused.
  std::uint64_t castBand(const Ray& ray, SemanticMap& map, BlockIndexSet& changed) const;

  const TsdfSettings& s_;
  std::function<bool(const VoxelIndex&)> admit_;
  const std::vector<std::uint8_t>* behind_by_label_ = nullptr;
  float behind_ = 0;
};

}  // namespace semesh::tsdf
