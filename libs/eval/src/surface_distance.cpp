#include "semesh/eval/surface_distance.hpp"

#include "semesh/spatial_key.hpp"

#include <algorithm>
#include <cmath>

namespace semesh::eval {

namespace {

Eigen::Vector3d closestOnSegment(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (!(len2 > 0)) return a;
  return a + std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) * ab;
}

}  // namespace

// The Voronoi-region walk over the triangle's vertices, edges and face (as in Ericson,
// Real-Time Collision Detection, 5.1.5), with a segment fall-back for triangles without area.
Eigen::Vector3d closestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  if (!(ab.cross(ac).squaredNorm() > 1e-24 * std::max(1.0, ab.squaredNorm() * ac.squaredNorm()))) {
    Eigen::Vector3d best = closestOnSegment(p, a, b);
    for (const Eigen::Vector3d& q : {closestOnSegment(p, b, c), closestOnSegment(p, c, a)})
      if ((q - p).squaredNorm() < (best - p).squaredNorm()) best = q;
    return best;
  }
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

TriangleSurface::TriangleSurface(std::vector<Eigen::Vector3f> vertices, std::vector<Eigen::Vector3i> faces, double cell)
    : vertices_(std::move(vertices)), cell_(cell) {
  faces_.reserve(faces.size());
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const Eigen::Vector3i& t = faces[f];
    bool ok = true;
    for (int k = 0; k < 3; ++k)
      ok = ok && t[k] >= 0 && static_cast<std::size_t>(t[k]) < vertices_.size() && vertices_[static_cast<std::size_t>(t[k])].allFinite();
    if (!ok) {
      ++skipped_;
      continue;
    }
    faces_.push_back(t);
    original_face_.push_back(static_cast<std::uint32_t>(f));
  }
  build();
}

TriangleSurface::TriangleSurface(const SemanticMesh& mesh, double cell)
    : TriangleSurface(
          [&] {
            std::vector<Eigen::Vector3f> v;
            v.reserve(mesh.vertices.size());
            for (const auto& p : mesh.vertices) v.push_back(p.getVector3fMap());
            return v;
          }(),
          [&] {
            std::vector<Eigen::Vector3i> f;
            f.reserve(mesh.faces.size());
            for (const auto& t : mesh.faces) f.emplace_back(static_cast<int>(t[0]), static_cast<int>(t[1]), static_cast<int>(t[2]));
            return f;
          }(),
          cell) {}

TriangleSurface::Key TriangleSurface::keyOf(const Eigen::Vector3i& c) const {
  return spatialKey(c);
}

Eigen::Vector3i TriangleSurface::cellOf(const Eigen::Vector3f& p) const {
  return (p.cast<double>() / cell_).array().floor().cast<int>();
}

void TriangleSurface::build() {
  if (faces_.empty()) {
    if (!(cell_ > 0)) cell_ = 0.25;
    return;
  }
  auto boxOf = [&](const Eigen::Vector3i& t, Eigen::Vector3f& lo, Eigen::Vector3f& hi) {
    lo = hi = vertices_[static_cast<std::size_t>(t[0])];
    for (int k = 1; k < 3; ++k) {
      lo = lo.cwiseMin(vertices_[static_cast<std::size_t>(t[k])]);
      hi = hi.cwiseMax(vertices_[static_cast<std::size_t>(t[k])]);
    }
  };
  if (!(cell_ > 0)) {
    // Twice the median triangle extent, within [5 cm, 50 cm]: a few triangles per cell
    // for a fine reconstruction, and few cells per triangle for large ground-truth quads.
    std::vector<float> extent(faces_.size());
    for (std::size_t f = 0; f < faces_.size(); ++f) {
      Eigen::Vector3f lo, hi;
      boxOf(faces_[f], lo, hi);
      extent[f] = (hi - lo).maxCoeff();
    }
    std::nth_element(extent.begin(), extent.begin() + static_cast<std::ptrdiff_t>(extent.size() / 2), extent.end());
    cell_ = std::clamp(2.0 * extent[extent.size() / 2], 0.05, 0.5);
  }
  // Coarser cells while the lists would hold more than ~64 entries a face on average.
  for (;;) {
    double entries = 0;
    for (const auto& t : faces_) {
      Eigen::Vector3f lo, hi;
      boxOf(t, lo, hi);
      entries += ((cellOf(hi) - cellOf(lo)).array() + 1).cast<double>().prod();
    }
    if (entries <= 64.0 * static_cast<double>(faces_.size()) + 1e6) break;
    cell_ *= 1.5;
  }
  // Two passes: count per cell, then fill (a CSR layout: one allocation for all lists).
  std::unordered_map<Key, std::uint32_t> count;
  auto forCells = [&](const Eigen::Vector3i& t, auto&& fn) {
    Eigen::Vector3f lo, hi;
    boxOf(t, lo, hi);
    const Eigen::Vector3i a = cellOf(lo), b = cellOf(hi);
    for (int z = a.z(); z <= b.z(); ++z)
      for (int y = a.y(); y <= b.y(); ++y)
        for (int x = a.x(); x <= b.x(); ++x) fn(keyOf({x, y, z}));
  };
  for (const auto& t : faces_) forCells(t, [&](Key k) { ++count[k]; });
  std::uint32_t offset = 0;
  cells_.reserve(count.size());
  for (const auto& [k, n] : count) {
    cells_[k] = {offset, offset};
    offset += n;
  }
  entries_.resize(offset);
  for (std::size_t f = 0; f < faces_.size(); ++f)
    forCells(faces_[f], [&](Key k) { entries_[cells_[k].second++] = static_cast<std::uint32_t>(f); });
}

TriangleSurface::Hit TriangleSurface::closest(const Eigen::Vector3f& q, float radius) const {
  Hit hit;
  if (faces_.empty() || !q.allFinite() || !(radius >= 0)) return hit;
  const Eigen::Vector3d p = q.cast<double>();
  const Eigen::Vector3i c = cellOf(q);
  double best2 = static_cast<double>(radius) * radius;
  std::uint32_t best_face = 0;
  bool found = false;
  auto visit = [&](int x, int y, int z) {
    const auto it = cells_.find(keyOf({c.x() + x, c.y() + y, c.z() + z}));
    if (it == cells_.end()) return;
    for (std::uint32_t e = it->second.first; e < it->second.second; ++e) {
      const Eigen::Vector3i& t = faces_[entries_[e]];
      const Eigen::Vector3d cp = closestPointOnTriangle(p, vertices_[static_cast<std::size_t>(t[0])].cast<double>(),
                                                        vertices_[static_cast<std::size_t>(t[1])].cast<double>(),
                                                        vertices_[static_cast<std::size_t>(t[2])].cast<double>());
      const double d2 = (cp - p).squaredNorm();
      if (d2 <= best2) {
        best2 = d2;
        best_face = entries_[e];
        found = true;
      }
    }
  };
  // Ring k holds the cells at Chebyshev distance k from the query's cell; every point in
  // ring k + 1 or beyond lies at least k cells away, which bounds the search.
  const int max_ring = static_cast<int>(std::ceil(radius / cell_)) + 1;
  for (int k = 0; k <= max_ring; ++k) {
    if (k == 0) {
      visit(0, 0, 0);
    } else {
      for (int x = -k; x <= k; ++x)
        for (int y = -k; y <= k; ++y) {
          if (std::abs(x) == k || std::abs(y) == k) {
            for (int z = -k; z <= k; ++z) visit(x, y, z);
          } else {
            visit(x, y, -k);
            visit(x, y, k);
          }
        }
    }
    const double reach = k * cell_;
    if (reach * reach >= best2) break;  // nothing closer than the best (or the radius) remains
  }
  if (found) {
    hit.distance = static_cast<float>(std::sqrt(best2));
    hit.face = original_face_[best_face];
  }
  return hit;
}

}  // namespace semesh::eval
