#pragma once
// An optional hand-off between an integrator and an uncertainty stage, outside the stage
// interfaces: an integrator that groups each scan's points by block and voxel anyway can
// hand the groups on, so that an uncertainty stage that folds points per voxel does not
// group the same points a second time. A plugin opts in by also deriving from
// GroupedPointsSource (integrators) or GroupedPointsSink (uncertainty stages); the host
// connects the two when both do (semesh/host/uncertainty_feed.hpp), and otherwise the
// uncertainty stage gets the points through Uncertainty::observe as usual.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "semesh/export.hpp"
#include "semesh/voxel_block_map.hpp"

namespace semesh {

/// One scan's integrated points grouped by the map block their hit falls in and, within a
/// block, by voxel (each voxel's points in scan order).
struct GroupedScanPoints {
  struct Point {
    Eigen::Vector3f offset = Eigen::Vector3f::Zero();  ///< from the centre of its voxel [m], world axes
    std::uint16_t local = 0;                           ///< its voxel's linear index in the block
  };
  std::vector<BlockIndex> blocks;     ///< group -> block
  std::vector<std::uint32_t> starts;  ///< group g is points[starts[g], starts[g + 1])
  std::vector<Point> points;
};

/// An integrator that can keep each scan's points grouped.
class SEMESH_API GroupedPointsSource {
 public:
  virtual ~GroupedPointsSource();
  /// Asks it to keep each scan's points grouped from now on. False: it cannot, and
  /// groupedPoints() stays null.
  virtual bool keepGroupedPoints() = 0;
  /// The last integrated scan's points, grouped; null unless keepGroupedPoints() said yes.
  virtual const GroupedScanPoints* groupedPoints() const = 0;
};

/// An uncertainty stage that can take a scan's points grouped instead of through observe().
class SEMESH_API GroupedPointsSink {
 public:
  virtual ~GroupedPointsSink();
  /// True when observeGrouped() can stand in for observe() (it may depend on a parameter).
  virtual bool takesGroupedPoints() const = 0;
  /// The scan just integrated, as the integrator grouped its points; called instead of
  /// observe(), before update().
  virtual void observeGrouped(const GroupedScanPoints& points) = 0;
};

}  // namespace semesh
