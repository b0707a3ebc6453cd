#pragma once
// The part of the ground truth the LiDAR reached: the noise-free hits of every ray of a
// recording, thinned to one hit per cell, written beside the ground truth as
// gt_observed.ply. `semesh eval mesh --observed-gt` scores completeness on the ground
// truth near these hits only, so the sides no scan reached stop counting as missed.
#include <cstdint>
#include <string>
#include <unordered_set>
#include <vector>

#include <Eigen/Core>

#include "semesh/sim/sensors.hpp"

namespace semesh::sim {

class ObservedSurface {
 public:
  /// cell: edge of the cells that keep one hit each (the first in recording order).
  explicit ObservedSurface(double cell);
  void add(const SimulatedScan& scan);
  std::size_t size() const { return points_.size(); }
  /// A PLY point cloud: x, y, z (float) and the hit triangle's class (ushort `label`).
  void write(const std::string& path) const;

 private:
  double cell_;
  std::unordered_set<std::uint64_t> cells_;
  std::vector<Eigen::Vector3f> points_;
  std::vector<std::uint16_t> labels_;
};

}  // namespace semesh::sim
