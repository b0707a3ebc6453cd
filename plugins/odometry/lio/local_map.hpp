#pragma once
// The incremental local map the scan is registered against: cubic cells of `resolution`,
// one point per cell (the map is downsampled as it grows, as FAST-LIO2's ikd-tree does),
// with nearest-neighbour search over the 27 cells around a query. Cells live in a flat
// open-addressing hash table: the search is the odometry's hot loop, and node-based maps
// spend it on cache misses.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace semesh::lio {

class LocalMap {
 public:
  explicit LocalMap(double resolution);
  /// Adds a world point unless its cell already holds one. Returns true when added.
  bool insert(const Eigen::Vector3d& p);
  /// Up to k nearest points within the 3x3x3 cells around q, nearest first.
  int nearest(const Eigen::Vector3d& q, int k, Eigen::Vector3d* out, double* sq_dist) const;
  /// Removes cells farther than `radius` from `center` (bounds memory on long runs).
  void prune(const Eigen::Vector3d& center, double radius);
  std::size_t size() const { return count_; }
  bool empty() const { return count_ == 0; }

 private:
  using Key = std::uint64_t;
  static constexpr Key kEmpty = ~Key(0);
  struct Slot {
    Key key = kEmpty;
    Eigen::Vector3f point;
  };
  static Key pack(std::int64_t x, std::int64_t y, std::int64_t z) {
    return (static_cast<Key>(x & 0x1FFFFF) << 42) | (static_cast<Key>(y & 0x1FFFFF) << 21) | static_cast<Key>(z & 0x1FFFFF);
  }
  static std::size_t hash(Key k) {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    return static_cast<std::size_t>(k);
  }
  const Slot* find(Key k) const;
  void grow();

  double res_, inv_;
  std::vector<Slot> slots_;
  std::size_t count_ = 0;
};

}  // namespace semesh::lio
