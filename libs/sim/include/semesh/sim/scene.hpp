#pragma once
// Procedural indoor cultural-heritage halls as labelled triangle meshes: floor, walls with
// door and window openings, barrel vault, two colonnades with arcades, a gallery with thin
// railings reached by stairs, benches. Every triangle carries an ADE20K class and an
// instance id. Several variants come from the seed.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace semesh::sim {

/// ADE20K (0-based) class ids used by the scenes.
namespace cls {
constexpr std::uint16_t kWall = 0, kFloor = 3, kCeiling = 5, kWindow = 8, kDoor = 14, kRailing = 38,
                        kColumn = 42, kStairs = 53, kBench = 69;
}

struct Scene {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;
  std::vector<std::uint16_t> tri_class;
  std::vector<std::uint32_t> tri_instance;

  /// Axis-aligned footprint of the free walking area (where trajectories may go).
  Eigen::Vector2d walk_min, walk_max;
  double length = 0, width = 0, wall_height = 0;
  std::string description;

  std::uint32_t newInstance() { return next_instance_++; }
  void addTriangle(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c, std::uint16_t cls,
                   std::uint32_t instance);
  /// A planar quad a-b-c-d (counter-clockwise seen from the side its normal faces).
  void addQuad(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c, const Eigen::Vector3f& d,
               std::uint16_t cls, std::uint32_t instance);
  /// An axis-aligned box with outward faces.
  void addBox(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, std::uint16_t cls, std::uint32_t instance,
              bool bottom = true);
  /// A closed cylinder between two points.
  void addCylinder(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float radius, int sides, std::uint16_t cls,
                   std::uint32_t instance);
  double surfaceArea() const;

 private:
  std::uint32_t next_instance_ = 1;
};

struct SceneOptions {
  std::string kind = "hall";
  std::uint64_t seed = 1;
};

/// Builds a scene; throws semesh::Error for an unknown kind.
Scene buildScene(const SceneOptions& options);

}  // namespace semesh::sim
