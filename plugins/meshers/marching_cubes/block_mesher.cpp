#include "block_mesher.hpp"

#include <algorithm>
#include <cmath>

#include <vtkMarchingCubesTriangleCases.h>

#include "semesh/util/colour_maps.hpp"

namespace semesh::mc {

namespace {

constexpr int kEdge = SemanticMap::kBlockEdge;
constexpr int kSpan = kEdge + 1;  // the block's voxels plus one layer of its +x/+y/+z neighbours

constexpr const auto& kCorner = kCubeCorner;
constexpr const auto& kEdgeCorners = kCubeEdge;

}  // namespace

void meshBlock(const SemanticMap& map, const BlockIndex& index, const ColourTable& colours, const MesherParams& params,
               BlockMesh& out) {
  out.clear();
  const SemanticMap::Block* blocks[8];
  for (int d = 0; d < 8; ++d) blocks[d] = map.find(index + BlockIndex(d & 1, (d >> 1) & 1, (d >> 2) & 1));
  if (!blocks[0]) return;
  // The 9^3 corner values: distance, and a state byte (0 unobserved, 1 negative, 2 positive).
  std::array<float, kSpan * kSpan * kSpan> sdf;
  std::array<std::uint8_t, kSpan * kSpan * kSpan> state;
  int positives = 0, negatives = 0;
  for (int z = 0; z < kSpan; ++z)
    for (int y = 0; y < kSpan; ++y)
      for (int x = 0; x < kSpan; ++x) {
        const int g = x + kSpan * (y + kSpan * z);
        const SemanticMap::Block* b = blocks[(x >> 3) | ((y >> 3) << 1) | ((z >> 3) << 2)];
        if (!b) {
          state[static_cast<std::size_t>(g)] = 0;
          continue;
        }
        const SemanticVoxel& v = b->at(x & 7, y & 7, z & 7);
        const bool observed = v.weight >= params.min_weight;
        sdf[static_cast<std::size_t>(g)] = v.sdf;
        const std::uint8_t st = observed ? (v.sdf >= 0.0f ? 2 : 1) : 0;
        state[static_cast<std::size_t>(g)] = st;
        positives += st == 2;
        negatives += st == 1;
      }
  // Most blocks a scan touches have no zero crossing among observed voxels.
  if (positives == 0 || negatives == 0) return;
  auto voxelAt = [&](int x, int y, int z) -> const SemanticVoxel& {
    return blocks[(x >> 3) | ((y >> 3) << 1) | ((z >> 3) << 2)]->at(x & 7, y & 7, z & 7);
  };
  const vtkMarchingCubesTriangleCases* cases = vtkMarchingCubesTriangleCases::GetCases();
  const double vs = map.voxelSize();
  const Eigen::Vector3i base = index * kEdge;
  // Local vertex of each grid edge whose lower end lies in the 9^3 span.
  std::array<std::int32_t, kSpan * kSpan * kSpan * 3> vertex_of;
  vertex_of.fill(-1);
  auto vertexOn = [&](int x, int y, int z, int edge) -> std::uint32_t {
    const int* ca = kCorner[kEdgeCorners[edge][0]];
    const int* cb = kCorner[kEdgeCorners[edge][1]];
    // The edge's lower end and axis, independent of which cell asks.
    const int lx = x + std::min(ca[0], cb[0]), ly = y + std::min(ca[1], cb[1]), lz = z + std::min(ca[2], cb[2]);
    const int axis = ca[0] != cb[0] ? 0 : (ca[1] != cb[1] ? 1 : 2);
    std::int32_t& slot = vertex_of[static_cast<std::size_t>(((lx + kSpan * (ly + kSpan * lz)) * 3) + axis)];
    if (slot >= 0) return static_cast<std::uint32_t>(slot);
    const int hx = lx + (axis == 0), hy = ly + (axis == 1), hz = lz + (axis == 2);
    const float sa = sdf[static_cast<std::size_t>(lx + kSpan * (ly + kSpan * lz))];
    const float sb = sdf[static_cast<std::size_t>(hx + kSpan * (hy + kSpan * hz))];
    // Kept off the corners so that no two edges of a cell share a position.
    const float t = std::clamp(sa / (sa - sb), 1e-3f, 1.0f - 1e-3f);
    Eigen::Vector3d p = (Eigen::Vector3d(base.x() + lx, base.y() + ly, base.z() + lz).array() + 0.5).matrix() * vs;
    p[axis] += t * vs;
    const SemanticVoxel& nearest = t < 0.5f ? voxelAt(lx, ly, lz) : voxelAt(hx, hy, hz);
    const auto id = static_cast<std::uint32_t>(out.vertices.size());
    out.vertices.push_back(surfaceVertex(p, nearest, colours));
    out.edge_keys.push_back(edgeKey(Eigen::Vector3i(base.x() + lx, base.y() + ly, base.z() + lz), axis));
    slot = static_cast<std::int32_t>(id);
    return id;
  };
  // Offsets of the cell corners in the 9^3 grid, in VTK's order.
  int offset[8];
  for (int k = 0; k < 8; ++k) offset[k] = kCorner[k][0] + kSpan * (kCorner[k][1] + kSpan * kCorner[k][2]);
  for (int z = 0; z < kEdge; ++z)
    for (int y = 0; y < kEdge; ++y)
      for (int x = 0; x < kEdge; ++x) {
        const int g0 = x + kSpan * (y + kSpan * z);
        int code = 0, observed = 0;
        for (int k = 0; k < 8; ++k) {
          const std::uint8_t st = state[static_cast<std::size_t>(g0 + offset[k])];
          observed += st != 0;
          code |= (st == 2) << k;
        }
        if (observed != 8 || code == 0 || code == 255) continue;
        float c[8];
        for (int k = 0; k < 8; ++k) c[k] = sdf[static_cast<std::size_t>(g0 + offset[k])];
        // The cell's trilinear gradient points to the free (positive) side: triangles are
        // wound so that their normal agrees with it.
        const Eigen::Vector3f grad((c[1] + c[2] + c[5] + c[6]) - (c[0] + c[3] + c[4] + c[7]),
                                   (c[2] + c[3] + c[6] + c[7]) - (c[0] + c[1] + c[4] + c[5]),
                                   (c[4] + c[5] + c[6] + c[7]) - (c[0] + c[1] + c[2] + c[3]));
        const int* edges = cases[code].edges;
        for (int e = 0; edges[e] >= 0; e += 3) {
          std::array<std::uint32_t, 3> tri{vertexOn(x, y, z, edges[e]), vertexOn(x, y, z, edges[e + 1]), vertexOn(x, y, z, edges[e + 2])};
          const Eigen::Vector3f p0 = out.vertices[tri[0]].getVector3fMap(), p1 = out.vertices[tri[1]].getVector3fMap(),
                                p2 = out.vertices[tri[2]].getVector3fMap();
          if ((p1 - p0).cross(p2 - p0).dot(grad) < 0) std::swap(tri[1], tri[2]);
          // The class and instance of the cell corner nearest the triangle's centroid.
          const Eigen::Vector3f rel = (p0 + p1 + p2) / (3.0f * static_cast<float>(vs)) -
                                      Eigen::Vector3f(base.x() + x + 0.5f, base.y() + y + 0.5f, base.z() + z + 0.5f);
          const SemanticVoxel& nearest = voxelAt(x + (rel.x() >= 0.5f), y + (rel.y() >= 0.5f), z + (rel.z() >= 0.5f));
          out.triangles.push_back(tri);
          out.triangle_label.push_back(nearest.label);
          out.triangle_instance.push_back(nearest.instance);
        }
      }
}

MeshVertex surfaceVertex(const Eigen::Vector3d& p, const SemanticVoxel& nearest, const ColourTable& colours) {
  MeshVertex mv;
  mv.x = static_cast<float>(p.x());
  mv.y = static_cast<float>(p.y());
  mv.z = static_cast<float>(p.z());
  mv.data[3] = 1.0f;
  mv.normal_x = mv.normal_y = mv.normal_z = 0.0f;
  mv.data_n[3] = 0.0f;
  const auto& rgb = colours[nearest.label];
  mv.r = rgb[0];
  mv.g = rgb[1];
  mv.b = rgb[2];
  mv.a = 255;
  mv.label = nearest.label;
  mv.instance = nearest.instance;
  mv.s_sem = nearest.semanticScore();
  mv.s_geom = nearest.geometricScore();
  return mv;
}

ColourTable makeColourTable(const ClassTable& classes) {
  ColourTable t(0x10000, kUnlabelledColour);
  for (const ClassInfo& c : classes.all()) t[c.id] = classes.colourOf(c.id);
  return t;
}

}  // namespace semesh::mc
