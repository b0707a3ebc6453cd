#pragma once
// Maps filled from analytic signed distance fields, for mesher and exporter tests.
#include <algorithm>
#include <cmath>
#include <functional>

#include "semesh/voxel_block_map.hpp"

namespace semesh::test {

using Sdf = std::function<double(const Eigen::Vector3d&)>;

/// Fills every voxel of the blocks covering [lo, hi] with the clipped field, weight 1,
/// label 1 for x < 0 and 2 otherwise (instance 10 + label).
inline BlockIndexSet fill(SemanticMap& map, const Sdf& f, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double mu) {
  BlockIndexSet touched;
  const BlockIndex blo = SemanticMap::blockOf(map.voxelIndexOf(lo)), bhi = SemanticMap::blockOf(map.voxelIndexOf(hi));
  for (int bz = blo.z(); bz <= bhi.z(); ++bz)
    for (int by = blo.y(); by <= bhi.y(); ++by)
      for (int bx = blo.x(); bx <= bhi.x(); ++bx) {
        SemanticMap::Block& b = map.allocate(BlockIndex(bx, by, bz));
        touched.insert(b.index);
        for (int z = 0; z < 8; ++z)
          for (int y = 0; y < 8; ++y)
            for (int x = 0; x < 8; ++x) {
              const Eigen::Vector3d c = map.voxelCenter(b.index * 8 + Eigen::Vector3i(x, y, z));
              SemanticVoxel& v = b.at(x, y, z);
              const double d = f(c);
              if (std::abs(d) > 2 * mu && v.weight > 0) continue;  // keep an earlier surface
              v.sdf = static_cast<float>(std::clamp(d, -mu, mu));
              v.weight = 1.0f;
              v.label = c.x() < 0 ? 1 : 2;
              v.instance = static_cast<std::uint16_t>(10 + v.label);
            }
      }
  return touched;
}

inline double sphere(const Eigen::Vector3d& p, const Eigen::Vector3d& c, double r) { return (p - c).norm() - r; }

inline double box(const Eigen::Vector3d& p, const Eigen::Vector3d& half) {
  const Eigen::Vector3d q = p.cwiseAbs() - half;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

}  // namespace semesh::test
