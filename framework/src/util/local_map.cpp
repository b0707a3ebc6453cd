#include "semesh/util/local_map.hpp"

#include <cmath>

#include <Eigen/Dense>
#include <utility>
#include <vector>

namespace semesh {

LocalMap::LocalMap(double resolution) : inv_(1.0 / resolution) {}

bool LocalMap::insert(const Eigen::Vector3d& p) {
  bool added = false;
  cells_.findOrInsert(spatialKey(cellOf(p.x()), cellOf(p.y()), cellOf(p.z())), [&] { return Eigen::Vector3f(p.cast<float>()); }, &added);
  return added;
}

int LocalMap::gatherCandidates(const Eigen::Vector3d& q, Eigen::Vector3f* out) const {
  const std::int64_t cx = cellOf(q.x()), cy = cellOf(q.y()), cz = cellOf(q.z());
  // The 27 lookups are cache misses into a large table: all are requested first, so that
  // they overlap, then read in the same order as always.
  std::uint64_t keys[27];
  int m = 0;
  for (std::int64_t dx = -1; dx <= 1; ++dx)
    for (std::int64_t dy = -1; dy <= 1; ++dy)
      for (std::int64_t dz = -1; dz <= 1; ++dz) {
        keys[m] = spatialKey(cx + dx, cy + dy, cz + dz);
        cells_.prefetch(keys[m++]);
      }
  int n = 0;
  for (const std::uint64_t key : keys)
    if (const Eigen::Vector3f* cell = cells_.find(key)) out[n++] = *cell;
  return n;
}

int LocalMap::nearestAmong(const Eigen::Vector3f* candidates, int count, const Eigen::Vector3d& q, int k, Eigen::Vector3d* out,
                           double* sq) {
  int n = 0;
  for (int c = 0; c < count; ++c) {
    const Eigen::Vector3d p = candidates[c].cast<double>();
    const double d = (p - q).squaredNorm();
    // Insertion into the sorted top-k.
    int i;
    if (n < k) {
      i = n++;
    } else {
      if (d >= sq[k - 1]) continue;
      i = k - 1;
    }
    while (i > 0 && sq[i - 1] > d) {
      sq[i] = sq[i - 1];
      out[i] = out[i - 1];
      --i;
    }
    sq[i] = d;
    out[i] = p;
  }
  return n;
}

int LocalMap::nearest(const Eigen::Vector3d& q, int k, Eigen::Vector3d* out, double* sq) const {
  Eigen::Vector3f candidates[27];
  return nearestAmong(candidates, gatherCandidates(q, candidates), q, k, out, sq);
}

bool LocalMap::fitPlane(const Eigen::Vector3d& q, double max_sq_dist, double flatness, LocalPlane& pl) const {
  Eigen::Vector3f candidates[27];
  return fitPlaneAmong(candidates, gatherCandidates(q, candidates), q, max_sq_dist, flatness, pl);
}

bool LocalMap::fitPlaneAmong(const Eigen::Vector3f* candidates, int count, const Eigen::Vector3d& q, double max_sq_dist,
                             double flatness, LocalPlane& pl) {
  Eigen::Vector3d nb[5];
  double d2[5];
  if (nearestAmong(candidates, count, q, 5, nb, d2) < 5 || d2[4] > max_sq_dist) return false;
  // n . x + d = 0 through the points: least squares on n / d with the normal equations
  // (the plane does not pass through the origin of the world frame at these distances).
  Eigen::Matrix3d AtA = Eigen::Matrix3d::Zero();
  Eigen::Vector3d Atb = Eigen::Vector3d::Zero();
  for (const auto& x : nb) {
    AtA += x * x.transpose();
    Atb -= x;
  }
  const Eigen::Vector3d n = AtA.ldlt().solve(Atb);
  const double norm = n.norm();
  if (!(norm > 1e-9) || !std::isfinite(norm)) return false;
  pl.d = 1.0 / norm;
  pl.n = n / norm;
  for (const auto& x : nb)
    if (std::abs(pl.n.dot(x) + pl.d) > flatness) return false;
  return true;
}

void LocalMap::prune(const Eigen::Vector3d& c, double radius) {
  const float r2 = static_cast<float>(radius * radius);
  const Eigen::Vector3f cf = c.cast<float>();
  std::vector<std::pair<std::uint64_t, Eigen::Vector3f>> keep;
  cells_.forEach([&](std::uint64_t key, const Eigen::Vector3f& p) {
    if ((p - cf).squaredNorm() <= r2) keep.emplace_back(key, p);
  });
  std::size_t capacity = kFirstCapacity;
  while (capacity < 2 * keep.size() + 2) capacity *= 2;
  cells_ = FlatKeyTable<Eigen::Vector3f>(capacity, kMaxLoadPercent);
  for (const auto& [key, p] : keep) cells_.insertNew(key, p);
}

}  // namespace semesh
