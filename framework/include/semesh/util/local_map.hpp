#pragma once
// The incremental local map the scan is registered against: cubic cells of `resolution`,
// one point per cell (the map is downsampled as it grows, as FAST-LIO2's ikd-tree does),
// with nearest-neighbour search over the 27 cells around a query. Cells live in the flat
// spatial table (semesh/spatial_key.hpp): the search is the odometry's hot loop, and
// node-based maps spend it on cache misses.
#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include "semesh/export.hpp"
#include "semesh/spatial_key.hpp"

namespace semesh {

/// A plane n . x + d = 0 with unit normal n.
struct LocalPlane {
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  double d = 0;
  bool valid = false;
};

class SEMESH_API LocalMap {
 public:
  explicit LocalMap(double resolution);
  /// Adds a world point unless its cell already holds one. Returns true when added.
  bool insert(const Eigen::Vector3d& p);
  /// Up to k nearest points within the 3x3x3 cells around q, nearest first.
  int nearest(const Eigen::Vector3d& q, int k, Eigen::Vector3d* out, double* sq_dist) const;
  /// The plane through the 5 map points nearest to q, when all lie within
  /// sqrt(max_sq_dist) of q and within `flatness` of the plane: the point-to-plane
  /// correspondence of both odometry plugins.
  bool fitPlane(const Eigen::Vector3d& q, double max_sq_dist, double flatness, LocalPlane& plane) const;
  /// Removes cells farther than `radius` from `center` (bounds memory on long runs).
  void prune(const Eigen::Vector3d& center, double radius);
  /// Calls fn(const Eigen::Vector3f&) for every map point, in table order.
  template <class Fn>
  void forEachPoint(Fn&& fn) const {
    cells_.forEach([&](std::uint64_t, const Eigen::Vector3f& p) { fn(p); });
  }
  std::size_t size() const { return cells_.size(); }
  bool empty() const { return cells_.empty(); }

 private:
  static constexpr std::size_t kFirstCapacity = 1 << 16;
  static constexpr unsigned kMaxLoadPercent = 50;  ///< probes stay short in the 27-cell search
  std::int64_t cellOf(double v) const { return static_cast<std::int64_t>(std::floor(v * inv_)); }

  double inv_;
  FlatKeyTable<Eigen::Vector3f> cells_{kFirstCapacity, kMaxLoadPercent};
};

}  // namespace semesh
