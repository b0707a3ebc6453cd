#include "semesh/sim/observed_surface.hpp"

#include <cmath>
#include <stdexcept>

#include "semesh/spatial_key.hpp"
#include "semesh/util/ply.hpp"

namespace semesh::sim {

ObservedSurface::ObservedSurface(double cell) : cell_(cell) {
  if (!(cell > 0)) throw std::invalid_argument("ObservedSurface: the cell edge must be positive");
}

void ObservedSurface::add(const SimulatedScan& scan) {
  for (const LidarTruth& t : scan.truth) {
    if (t.range <= 0) continue;
    if (!cells_.insert(spatialKeyOf(t.world, 1.0 / cell_)).second) continue;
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
