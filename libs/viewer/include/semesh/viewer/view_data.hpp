#pragma once
// What the viewers draw: points, optional triangles, and named per-vertex properties,
// read from any of the files semesh writes or reads (PLY with any properties, PCD, OBJ) or
// made from a mesh in memory.
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "semesh/util/colour_maps.hpp"
#include "semesh/mesh.hpp"

namespace semesh::view {

struct ViewData {
  std::string source;  ///< the file it came from (named in errors)
  std::vector<Eigen::Vector3f> points;
  std::vector<std::array<std::uint32_t, 3>> triangles;  ///< empty for a point cloud
  std::map<std::string, std::vector<float>> properties;  ///< per vertex, by name
  std::vector<Rgb> rgb;                                  ///< per vertex, when the file has colours
  std::size_t skipped_points = 0;                        ///< non-finite positions left out

  /// The per-vertex property `name`; throws DataError naming the file, the property and
  /// the ones the file does have.
  const std::vector<float>& property(const std::string& name, const std::string& wanted_for) const;
  bool has(const std::string& name) const { return properties.count(name) != 0; }
  /// "x, y, z, label, ..." as the file has them (for messages).
  std::string describeProperties() const;
};

/// Reads a .ply (binary or ASCII, any vertex properties; faces fanned into triangles),
/// .pcd (any fields; packed rgb unpacked) or .obj file. Throws DataError naming the file.
ViewData loadViewData(const std::string& path);

/// A semesh mesh with its properties label, instance, s_sem, s_geom and its colours.
ViewData viewDataFromMesh(const SemanticMesh& mesh, const std::string& source);

}  // namespace semesh::view
