#pragma once
// Exact distances from points to a triangle mesh, for `semesh eval mesh --distance surface`.
//
// Why not only nearest samples: a ground truth sampled at density rho puts a random
// surface point sqrt(1 / (pi rho)) from its nearest sample in RMS (2.8 cm at the
// simulator's 400 points per m^2), which is more than a 10 cm TSDF's own error on a wall.
// Point-to-point metrics then measure the sampling, not the reconstruction; distances to
// the triangles themselves do not have that floor.
//
// A uniform grid of cells, each listing the triangles whose bounding box overlaps it, is
// searched ring by ring around the query up to a caller's radius. Queries are const and
// safe from several threads. (VTK's static cell locator does the same job, but its closest
// point query is not documented as thread-safe in 9.1, and Embree's point query needs the
// same closest-point-on-triangle code around it; this is that code and a grid.)
#include <cstdint>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "semesh/mesh.hpp"

namespace semesh::eval {

/// The point of triangle (a, b, c) closest to p (also for degenerate triangles).
Eigen::Vector3d closestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c);

class TriangleSurface {
 public:
  /// Faces index `vertices`; faces with an index out of range or a non-finite corner are
  /// left out (counted in skippedFaces()). cell <= 0 picks one from the triangles' size.
  TriangleSurface(std::vector<Eigen::Vector3f> vertices, std::vector<Eigen::Vector3i> faces, double cell = 0);
  explicit TriangleSurface(const SemanticMesh& mesh, double cell = 0);

  struct Hit {
    float distance = INFINITY;  ///< INFINITY when no triangle lies within the radius
    std::uint32_t face = 0;     ///< index into the faces given to the constructor
  };
  /// The closest triangle within `radius` of q.
  Hit closest(const Eigen::Vector3f& q, float radius) const;

  std::size_t faceCount() const { return faces_.size(); }
  std::size_t skippedFaces() const { return skipped_; }
  double cellSize() const { return cell_; }

 private:
  using Key = std::uint64_t;
  Key keyOf(const Eigen::Vector3i& c) const;
  Eigen::Vector3i cellOf(const Eigen::Vector3f& p) const;
  void build();

  std::vector<Eigen::Vector3f> vertices_;
  std::vector<Eigen::Vector3i> faces_;
  std::vector<std::uint32_t> original_face_;
  std::size_t skipped_ = 0;
  double cell_ = 0;
  // Cell -> [begin, end) in entries_.
  std::unordered_map<Key, std::pair<std::uint32_t, std::uint32_t>> cells_;
  std::vector<std::uint32_t> entries_;
};

}  // namespace semesh::eval
