#pragma once
// The incremental local map the scan is registered against: cubic cells of `resolution`,
// one point per cell (the map is downsampled as it grows, as FAST-LIO2's ikd-tree does),
// with nearest-neighbour search over the 27 cells around a query. Cells live in the flat
// spatial table (semesh/spatial_key.hpp): the search is the odometry's hot loop, and
// node-based maps spend it on cache misses.
#include <cmath>
#include <cstdint>
#include <vector>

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
  /// insert() of point(0), ..., point(count - 1) in that order (the same map), each cell's
  /// slot asked for a few points ahead: a whole scan goes in, and every slot is a cache miss.
  template <class PointAt>
  void insertEach(std::size_t count, PointAt&& point) {
    constexpr std::size_t kAhead = 8;
    Eigen::Vector3d ahead[kAhead];
    std::uint64_t keys[kAhead];
    auto fetch = [&](std::size_t i) {
      ahead[i % kAhead] = point(i);
      const Eigen::Vector3d& p = ahead[i % kAhead];
      keys[i % kAhead] = cellKey(p);
      cells_.prefetch(keys[i % kAhead]);
    };
    for (std::size_t i = 0; i < count && i < kAhead; ++i) fetch(i);
    for (std::size_t i = 0; i < count; ++i) {
      const Eigen::Vector3f p = ahead[i % kAhead].cast<float>();
      const std::uint64_t key = keys[i % kAhead];
      if (i + kAhead < count) fetch(i + kAhead);
      cells_.findOrInsert(key, [&] { return p; });
    }
  }
  /// Up to k nearest points within the 3x3x3 cells around q, nearest first.
  int nearest(const Eigen::Vector3d& q, int k, Eigen::Vector3d* out, double* sq_dist) const;
  /// The plane through the 5 map points nearest to q, when all lie within
  /// sqrt(max_sq_dist) of q and within `flatness` of the plane: the point-to-plane
  /// correspondence of both odometry plugins.
  bool fitPlane(const Eigen::Vector3d& q, double max_sq_dist, double flatness, LocalPlane& plane) const;

  /// The key of q's cell: two queries with the same key search the same candidates.
  std::uint64_t cellKey(const Eigen::Vector3d& q) const { return spatialKey(cellOf(q.x()), cellOf(q.y()), cellOf(q.z())); }
  /// Writes the points of the 27 cells around q's cell into out (room for 27), in the order
  /// nearest() searches them; returns how many. nearestAmong and fitPlaneAmong on them give
  /// what nearest and fitPlane give for any query in that cell, while the map is unchanged.
  int gatherCandidates(const Eigen::Vector3d& q, Eigen::Vector3f* out) const;
  static int nearestAmong(const Eigen::Vector3f* candidates, int count, const Eigen::Vector3d& q, int k, Eigen::Vector3d* out,
                          double* sq_dist);
  static bool fitPlaneAmong(const Eigen::Vector3f* candidates, int count, const Eigen::Vector3d& q, double max_sq_dist,
                            double flatness, LocalPlane& plane);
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

/// The candidates of each of a scan's points, kept between the iterations of one
/// registration (the map does not change in between): a point still in the cell of its
/// first search is fitted again from the kept points, without the 27 table lookups. The
/// pose moves by centimetres between iterations and the cells are decimetres wide, so most
/// points are; the planes are those LocalMap::fitPlane gives either way.
class CandidateCache {
 public:
  /// Forgets every point's candidates; `points` queries follow, numbered 0..points-1.
  void reset(std::size_t points) {
    stored_.assign(points, 0);
    key_.resize(points);
    begin_.resize(points);
    count_.resize(points);
    pool_.clear();
  }

  /// map.fitPlane(q, ...) for query i, from the candidates kept for i when q is in the
  /// same cell as when they were gathered.
  bool fitPlane(const LocalMap& map, std::size_t i, const Eigen::Vector3d& q, double max_sq_dist, double flatness,
                LocalPlane& plane) {
    const std::uint64_t key = map.cellKey(q);
    if (!stored_[i]) {
      const std::size_t begin = pool_.size();
      pool_.resize(begin + 27);
      const int n = map.gatherCandidates(q, pool_.data() + begin);
      pool_.resize(begin + static_cast<std::size_t>(n));
      stored_[i] = 1;
      key_[i] = key;
      begin_[i] = begin;
      count_[i] = n;
    } else if (key_[i] != key) {
      Eigen::Vector3f fresh[27];
      return LocalMap::fitPlaneAmong(fresh, map.gatherCandidates(q, fresh), q, max_sq_dist, flatness, plane);
    }
    return LocalMap::fitPlaneAmong(pool_.data() + begin_[i], count_[i], q, max_sq_dist, flatness, plane);
  }

 private:
  std::vector<std::uint8_t> stored_;
  std::vector<std::uint64_t> key_;
  std::vector<std::size_t> begin_;
  std::vector<int> count_;
  std::vector<Eigen::Vector3f> pool_;
};

}  // namespace semesh
