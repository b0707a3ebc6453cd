#pragma once
// Marching cubes over one block of the map: the cells whose lowest corner is one of the
// block's voxel centres. Cells on the block's upper faces read voxels of the neighbouring
// blocks, so a block's mesh depends on itself and on its +x/+y/+z neighbours; when a block
// changes, it and its -x/-y/-z neighbours are meshed again.
//
// Vertices lie on grid edges between voxel centres and are keyed by that edge (lower
// voxel + axis), so the copies two blocks make of one edge's vertex are identical and the
// assembly welds them by key.
#include <array>
#include <cstdint>
#include <vector>

#include "semesh/class_table.hpp"
#include "semesh/mesh.hpp"
#include "semesh/voxel_block_map.hpp"

namespace semesh::mc {

struct MesherParams {
  float min_weight = 1e-3f;  ///< cells with a corner below this weight are not meshed
};

/// The surface pieces of one block, with per-vertex edge keys for welding.
struct BlockMesh {
  std::vector<std::uint64_t> edge_keys;  ///< per vertex
  std::vector<MeshVertex, Eigen::aligned_allocator<MeshVertex>> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;  ///< block-local vertex indices
  std::vector<std::uint16_t> triangle_label;
  std::vector<std::uint32_t> triangle_instance;
  void clear() {
    edge_keys.clear();
    vertices.clear();
    triangles.clear();
    triangle_label.clear();
    triangle_instance.clear();
  }
};

/// Cube corners in VTK's hexahedron order and the corners of each of its 12 edges: the case
/// table is VTK's (vtkMarchingCubesTriangleCases, a Debian library's well-tested table,
/// not a copy).
inline constexpr int kCubeCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
inline constexpr int kCubeEdge[12][2] = {{0, 1}, {1, 2}, {3, 2}, {0, 3}, {4, 5}, {5, 6}, {7, 6}, {4, 7}, {0, 4}, {1, 5}, {3, 7}, {2, 6}};

/// Key of the grid edge from voxel v along axis (0, 1, 2): 20 bits per coordinate.
inline std::uint64_t edgeKey(const Eigen::Vector3i& v, int axis) {
  auto part = [](int c) { return static_cast<std::uint64_t>(static_cast<std::uint32_t>(c + (1 << 19)) & 0xFFFFFu); };
  return part(v.x()) | part(v.y()) << 20 | part(v.z()) << 40 | static_cast<std::uint64_t>(axis) << 60;
}

/// RGB per label id (every id, so that the inner loop needs no map search).
using ColourTable = std::vector<std::array<std::uint8_t, 3>>;
ColourTable makeColourTable(const ClassTable& classes);

/// A mesh vertex at p with the class, instance, scores and class colour of `nearest`.
MeshVertex surfaceVertex(const Eigen::Vector3d& p, const SemanticVoxel& nearest, const ColourTable& colours);

/// Meshes block `index` of `map` into `out` (cleared first). Vertex colours come from
/// `colours` (the class colours; grey without a label).
void meshBlock(const SemanticMap& map, const BlockIndex& index, const ColourTable& colours, const MesherParams& params,
               BlockMesh& out);

}  // namespace semesh::mc
