#include "semesh/sim/observed_surface.hpp"

#include <cmath>
#include <stdexcept>

#include "semesh/util/ply.hpp"

namespace semesh::sim {

namespace {

/// 21 bits per axis: cells of 5 cm span +-52 km, far beyond any simulated scene.
std::uint64_t cellKey(const Eigen::Vector3f& p, double cell) {
  std::uint64_t key = 0;
  for (int k = 0; k < 3; ++k) {
    const auto c = static_cast<std::int64_t>(std::floor(p[k] / cell)) + (1 << 20);
    key = (key << 21) | (static_cast<std::uint64_t>(c) & 0x1FFFFF);
  }
  return key;
}

}  // namespace

ObservedSurface::ObservedSurface(double cell) : cell_(cell) {
  if (!(cell > 0)) throw std::invalid_argument("ObservedSurface: the cell edge must be positive");
}

void ObservedSurface::add(const SimulatedScan& scan) {
  for (const LidarTruth& t : scan.truth) {
    if (t.range <= 0) continue;
    if (!cells_.insert(cellKey(t.world, cell_)).second) continue;
    points_.push_back(t.world);
    labels_.push_back(t.label);
  }
}

void ObservedSurface::write(const std::string& path) const {
  using T = PlyWriter::Type;
  PlyWriter w(path);
  w.comment("semesh sim: noise-free LiDAR hits of the whole recording, the first in each cell of " + std::to_string(cell_) + " m");
  w.element("vertex", points_.size());
  for (const char* n : {"x", "y", "z"}) w.property(T::Float, n);
  w.property(T::UShort, "label");
  w.beginData();
  for (std::size_t i = 0; i < points_.size(); ++i) {
    for (int k = 0; k < 3; ++k) w.put(points_[i][k]);
    w.put(labels_[i]);
  }
  w.close();
}

}  // namespace semesh::sim
