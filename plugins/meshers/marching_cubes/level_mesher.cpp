#include "level_mesher.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <vector>

#include <vtkMarchingCubesTriangleCases.h>

namespace semesh::mc {

namespace {

constexpr int kEdge = SemanticMap::kBlockEdge;
constexpr int kCoarseN = kEdge + 1;        // coarse points of the block's cells: 0..8
constexpr int kCellLo = -1;                // cells whose refinement matters: -1..8
constexpr int kCellN = kEdge + 2;
constexpr int kFineLo = 2 * kCellLo;       // their fine points: -2..18
constexpr int kFineN = 2 * kCellN + 1;
constexpr std::uint64_t kFineKind = 1ull << 62;
constexpr std::uint64_t kCentreKind = 2ull << 62;  // and 3 << 62 for loops 4..7

/// One lattice point: its distance, its voxel (geometry and class), the voxel that holds
/// its instance and uncertainty scores (a fine sample's coarse voxel: the instance layer and
/// the uncertainty stage work on the coarse level), and 0 unobserved / 1 negative / 2
/// positive.
struct Sample {
  float sdf = 0.0f;
  const SemanticVoxel* voxel = nullptr;
  const SemanticVoxel* host = nullptr;
  std::uint8_t state = 0;

  /// The attributes a vertex or triangle takes from this sample.
  SemanticVoxel attributes() const {
    SemanticVoxel v = *voxel;
    v.instance = host->instance;
    v.s_sem = host->s_sem;
    v.s_geom = host->s_geom;
    return v;
  }
};

int floorDiv(int v, int d) { return v >= 0 ? v / d : -((-v + d - 1) / d); }

/// VTK's corner number of the unit-cube corner (dx, dy, dz).
constexpr int kCornerOf[2][2][2] = {{{0, 1}, {3, 2}}, {{4, 5}, {7, 6}}};  // [dz][dy][dx]

class AcrossLevels {
 public:
  AcrossLevels(const SemanticMap& map, const BlockIndex& index, const ColourTable& colours, const MesherParams& params,
               BlockMesh& out)
      : map_(map), index_(index), colours_(colours), params_(params), out_(out), coarse_base_(index * kEdge),
        fine_base_(index * (2 * kEdge)), vs_(map.voxelSize()), h_(map.voxelSize() * 0.5) {}

  void run() {
    out_.clear();
    if (!map_.find(index_) || !map_.fine()) return;
    gather();
    for (int z = 0; z < kEdge; ++z)
      for (int y = 0; y < kEdge; ++y)
        for (int x = 0; x < kEdge; ++x) meshCell(Eigen::Vector3i(x, y, z));
  }

 private:
  // ---- samples ----------------------------------------------------------------------

  const Sample& fineAt(const Eigen::Vector3i& f) const {
    return fine_[static_cast<std::size_t>((f.x() - kFineLo) + kFineN * ((f.y() - kFineLo) + kFineN * (f.z() - kFineLo)))];
  }
  const Sample& pointAt(const Eigen::Vector3i& p) const {
    return point_[static_cast<std::size_t>(p.x() + kCoarseN * (p.y() + kCoarseN * p.z()))];
  }
  bool refined(const Eigen::Vector3i& c) const {
    return refined_[static_cast<std::size_t>((c.x() - kCellLo) + kCellN * ((c.y() - kCellLo) + kCellN * (c.z() - kCellLo)))] != 0;
  }

  void gather() {
    auto observedState = [&](const SemanticVoxel& v) -> std::uint8_t {
      return v.weight >= params_.min_weight ? (v.sdf >= 0.0f ? 2 : 1) : 0;
    };
    // The coarse blocks around this one, for the coarse voxel each fine sample lies in.
    const SemanticMap::Block* around[27];
    for (int d = 0; d < 27; ++d) around[d] = map_.find(index_ + BlockIndex(d % 3 - 1, (d / 3) % 3 - 1, d / 9 - 1));
    auto coarseVoxel = [&](const Eigen::Vector3i& p) -> const SemanticVoxel* {  // local coarse point, -8..15
      const int bx = floorDiv(p.x(), kEdge), by = floorDiv(p.y(), kEdge), bz = floorDiv(p.z(), kEdge);
      const SemanticMap::Block* b = around[(bx + 1) + 3 * ((by + 1) + 3 * (bz + 1))];
      return b ? &b->at(p.x() - bx * kEdge, p.y() - by * kEdge, p.z() - bz * kEdge) : nullptr;
    };
    // Fine samples of the cells -1..8 (the fine blocks 2b-1 .. 2b+2 on each axis).
    fine_.assign(static_cast<std::size_t>(kFineN * kFineN * kFineN), Sample{});
    const SemanticMap& fine = *map_.fine();
    const Eigen::Vector3i lo = fine_base_.array() + kFineLo, hi = fine_base_.array() + kFineLo + kFineN - 1;
    for (int bz = floorDiv(lo.z(), kEdge); bz <= floorDiv(hi.z(), kEdge); ++bz)
      for (int by = floorDiv(lo.y(), kEdge); by <= floorDiv(hi.y(), kEdge); ++by)
        for (int bx = floorDiv(lo.x(), kEdge); bx <= floorDiv(hi.x(), kEdge); ++bx) {
          const SemanticMap::Block* b = fine.find(BlockIndex(bx, by, bz));
          if (!b) continue;
          for (int z = 0; z < kEdge; ++z)
            for (int y = 0; y < kEdge; ++y)
              for (int x = 0; x < kEdge; ++x) {
                const Eigen::Vector3i f = b->index * kEdge + Eigen::Vector3i(x, y, z) - fine_base_;
                if ((f.array() < kFineLo).any() || (f.array() >= kFineLo + kFineN).any()) continue;
                const SemanticVoxel& v = b->at(x, y, z);
                Sample& s = fine_[static_cast<std::size_t>((f.x() - kFineLo) + kFineN * ((f.y() - kFineLo) + kFineN * (f.z() - kFineLo)))];
                // Fine point u is centred in coarse voxel floor((u + 1) / 2).
                const SemanticVoxel* host = coarseVoxel(Eigen::Vector3i((f.x() + 1) >> 1, (f.y() + 1) >> 1, (f.z() + 1) >> 1));
                s = Sample{v.sdf, &v, host ? host : &v, observedState(v)};
              }
        }
    // A cell is refined when all 27 of its fine points are observed.
    refined_.assign(static_cast<std::size_t>(kCellN * kCellN * kCellN), 0);
    for (int z = 0; z < kCellN; ++z)
      for (int y = 0; y < kCellN; ++y)
        for (int x = 0; x < kCellN; ++x) {
          const Eigen::Vector3i c = Eigen::Vector3i(x, y, z).array() + kCellLo;
          bool all = true;
          for (int k = 0; k < 27 && all; ++k) all = fineAt(2 * c + Eigen::Vector3i(k % 3, (k / 3) % 3, k / 9)).state != 0;
          refined_[static_cast<std::size_t>(x + kCellN * (y + kCellN * z))] = all;
        }
    // Coarse points: the fine sample where it is observed, the coarse voxel otherwise.
    point_.assign(static_cast<std::size_t>(kCoarseN * kCoarseN * kCoarseN), Sample{});
    const SemanticMap::Block* blocks[8];
    for (int d = 0; d < 8; ++d) blocks[d] = map_.find(index_ + BlockIndex(d & 1, (d >> 1) & 1, (d >> 2) & 1));
    for (int z = 0; z < kCoarseN; ++z)
      for (int y = 0; y < kCoarseN; ++y)
        for (int x = 0; x < kCoarseN; ++x) {
          Sample& s = point_[static_cast<std::size_t>(x + kCoarseN * (y + kCoarseN * z))];
          const Sample& f = fineAt(Eigen::Vector3i(2 * x, 2 * y, 2 * z));
          if (f.state != 0) {
            s = f;
            continue;
          }
          const SemanticMap::Block* b = blocks[(x >> 3) | ((y >> 3) << 1) | ((z >> 3) << 2)];
          if (!b) continue;
          const SemanticVoxel& v = b->at(x & 7, y & 7, z & 7);
          s = Sample{v.sdf, &v, &v, observedState(v)};
        }
  }

  /// The coarse edge from point p along `axis` is split when a cell that has it is refined.
  bool edgeSplit(const Eigen::Vector3i& p, int axis) const {
    const int b = (axis + 1) % 3, c = (axis + 2) % 3;
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) {
        Eigen::Vector3i cell = p;
        cell[b] -= i;
        cell[c] -= j;
        if (refined(cell)) return true;
      }
    return false;
  }

  // ---- vertices ---------------------------------------------------------------------

  std::uint32_t addVertex(std::uint64_t key, const Eigen::Vector3d& p, const Sample& nearest) {
    auto [it, fresh] = vertex_of_.try_emplace(key, static_cast<std::uint32_t>(out_.vertices.size()));
    if (fresh) {
      out_.vertices.push_back(surfaceVertex(p, nearest.attributes(), colours_));
      out_.edge_keys.push_back(key);
    }
    return it->second;
  }

  /// The vertex on the edge from sample a (at `lower`) to sample b, `step` along `axis`,
  /// made once per key.
  std::uint32_t edgeVertex(std::uint64_t key, const Sample& a, const Sample& b, Eigen::Vector3d lower, double step, int axis) {
    if (auto it = vertex_of_.find(key); it != vertex_of_.end()) return it->second;
    const float t = std::clamp(a.sdf / (a.sdf - b.sdf), 1e-3f, 1.0f - 1e-3f);
    lower[axis] += t * step;
    return addVertex(key, lower, t < 0.5f ? a : b);
  }

  /// The vertex on the coarse edge from local point p along axis (block_mesher's formula).
  std::uint32_t coarseVertex(const Eigen::Vector3i& p, int axis) {
    const Eigen::Vector3i g = coarse_base_ + p;
    return edgeVertex(edgeKey(g, axis), pointAt(p), pointAt(p + Eigen::Vector3i::Unit(axis)),
                      (g.cast<double>().array() + 0.5).matrix() * vs_, vs_, axis);
  }

  /// The vertex on the fine edge from local fine point f along axis (fine point u sits at
  /// (u + 1) h).
  std::uint32_t fineVertex(const Eigen::Vector3i& f, int axis) {
    const Eigen::Vector3i g = fine_base_ + f;
    return edgeVertex(fineEdgeKey(g, axis), fineAt(f), fineAt(f + Eigen::Vector3i::Unit(axis)),
                      (g.cast<double>().array() + 1.0).matrix() * h_, h_, axis);
  }

  // ---- cells ------------------------------------------------------------------------

  void meshCell(const Eigen::Vector3i& c) {
    if (refined(c)) {
      for (int s = 0; s < 8; ++s) marchCell<true>(2 * c + Eigen::Vector3i(s & 1, (s >> 1) & 1, (s >> 2) & 1));
      return;
    }
    for (int k = 0; k < 8; ++k)
      if (pointAt(c + Eigen::Vector3i(kCubeCorner[k][0], kCubeCorner[k][1], kCubeCorner[k][2])).state == 0) return;
    bool split = false;
    for (int e = 0; e < 12 && !split; ++e) {
      const int* ca = kCubeCorner[kCubeEdge[e][0]];
      const int* cb = kCubeCorner[kCubeEdge[e][1]];
      const int axis = ca[0] != cb[0] ? 0 : (ca[1] != cb[1] ? 1 : 2);
      split = edgeSplit(c + Eigen::Vector3i(std::min(ca[0], cb[0]), std::min(ca[1], cb[1]), std::min(ca[2], cb[2])), axis);
    }
    if (split) transitionCell(c);
    else marchCell<false>(c);
  }

  /// Marching cubes on one cell: corner samples in VTK's order, `vertexOn(edge)` the
  /// vertex on cube edge e, corner 0 at `origin`, edge length `step`.
  template <typename VertexOn>
  void march(const Sample* const corner[8], VertexOn&& vertexOn, const Eigen::Vector3f& origin, float step) {
    int code = 0;
    for (int k = 0; k < 8; ++k) code |= (corner[k]->state == 2) << k;
    if (code == 0 || code == 255) return;
    float c[8];
    for (int k = 0; k < 8; ++k) c[k] = corner[k]->sdf;
    const Eigen::Vector3f grad((c[1] + c[2] + c[5] + c[6]) - (c[0] + c[3] + c[4] + c[7]),
                               (c[2] + c[3] + c[6] + c[7]) - (c[0] + c[1] + c[4] + c[5]),
                               (c[4] + c[5] + c[6] + c[7]) - (c[0] + c[1] + c[2] + c[3]));
    const int* edges = vtkMarchingCubesTriangleCases::GetCases()[code].edges;
    for (int e = 0; edges[e] >= 0; e += 3) {
      std::array<std::uint32_t, 3> tri{vertexOn(edges[e]), vertexOn(edges[e + 1]), vertexOn(edges[e + 2])};
      const Eigen::Vector3f p0 = out_.vertices[tri[0]].getVector3fMap(), p1 = out_.vertices[tri[1]].getVector3fMap(),
                            p2 = out_.vertices[tri[2]].getVector3fMap();
      if ((p1 - p0).cross(p2 - p0).dot(grad) < 0) std::swap(tri[1], tri[2]);
      const Eigen::Vector3f rel = ((p0 + p1 + p2) / 3.0f - origin) / step;
      addTriangle(tri, *corner[kCornerOf[rel.z() >= 0.5f][rel.y() >= 0.5f][rel.x() >= 0.5f]]);
    }
  }

  void addTriangle(const std::array<std::uint32_t, 3>& tri, const Sample& nearest) {
    out_.triangles.push_back(tri);
    out_.triangle_label.push_back(nearest.voxel->label);
    out_.triangle_instance.push_back(nearest.host->instance);
  }

  static void edgeEnds(int e, Eigen::Vector3i& lower, int& axis) {
    const int* ca = kCubeCorner[kCubeEdge[e][0]];
    const int* cb = kCubeCorner[kCubeEdge[e][1]];
    axis = ca[0] != cb[0] ? 0 : (ca[1] != cb[1] ? 1 : 2);
    lower = Eigen::Vector3i(std::min(ca[0], cb[0]), std::min(ca[1], cb[1]), std::min(ca[2], cb[2]));
  }

  /// An ordinary cell: coarse cell c, or (kFine) the fine cell whose lowest corner is
  /// local fine point c.
  template <bool kFine>
  void marchCell(const Eigen::Vector3i& c) {
    const Sample* corner[8];
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3i at = c + Eigen::Vector3i(kCubeCorner[k][0], kCubeCorner[k][1], kCubeCorner[k][2]);
      corner[k] = kFine ? &fineAt(at) : &pointAt(at);
    }
    // Fine point u sits at (u + 1) h, coarse point v at (v + 0.5) voxel.
    const Eigen::Vector3f origin = kFine ? Eigen::Vector3f(((fine_base_ + c).cast<float>().array() + 1.0f) * static_cast<float>(h_))
                                         : Eigen::Vector3f(((coarse_base_ + c).cast<float>().array() + 0.5f) * static_cast<float>(vs_));
    march(corner, [&](int e) {
      Eigen::Vector3i lower;
      int axis;
      edgeEnds(e, lower, axis);
      return kFine ? fineVertex(c + lower, axis) : coarseVertex(c + lower, axis);
    }, origin, static_cast<float>(kFine ? h_ : vs_));
  }

  // ---- transition cells ---------------------------------------------------------------

  /// Cell c's samples on the 3^3 fine positions q of the cell (0..2 on each axis): corners
  /// always, midpoints of split edges, centres of faces shared with refined cells.
  const Sample* cellSample(const Eigen::Vector3i& c, const Eigen::Vector3i& q) const {
    const int odd = (q.x() & 1) + (q.y() & 1) + (q.z() & 1);
    if (odd == 0) return &pointAt(c + q / 2);
    if (odd == 1) {
      const int axis = (q.x() & 1) ? 0 : ((q.y() & 1) ? 1 : 2);
      Eigen::Vector3i p = c + q / 2;  // q / 2 floors the odd coordinate to the edge's lower end
      if (!edgeSplit(p, axis)) return nullptr;
      return &fineAt(2 * c + q);
    }
    if (odd == 2) {
      const int axis = !(q.x() & 1) ? 0 : (!(q.y() & 1) ? 1 : 2);  // the face's normal
      Eigen::Vector3i across = c;
      across[axis] += q[axis] == 0 ? -1 : 1;
      if (!refined(across)) return nullptr;
      return &fineAt(2 * c + q);
    }
    return nullptr;
  }

  /// The vertex between neighbouring cell positions a and b (one or two fine steps apart).
  std::uint32_t crossingVertex(const Eigen::Vector3i& c, const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
    const Eigen::Vector3i lower = a.cwiseMin(b);
    const Eigen::Vector3i d = (a - b).cwiseAbs();
    const int axis = d.x() ? 0 : (d.y() ? 1 : 2);
    if (d[axis] == 2) return coarseVertex(c + lower / 2, axis);
    return fineVertex(2 * c + lower, axis);
  }

  struct Segment {
    std::uint32_t from, to;
  };

  /// Contour of one face polygon (cell positions in counter-clockwise order seen from
  /// outside the cell): each run of positive samples is cut off by a segment from the
  /// crossing that enters it to the crossing that leaves it.
  void polygonContour(const Eigen::Vector3i& c, const std::vector<Eigen::Vector3i>& ring, std::vector<Segment>& segments) {
    const std::size_t n = ring.size();
    std::vector<std::pair<std::uint32_t, bool>> crossings;  // vertex, entering a positive run
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3i& a = ring[i];
      const Eigen::Vector3i& b = ring[(i + 1) % n];
      const bool pa = cellSample(c, a)->state == 2, pb = cellSample(c, b)->state == 2;
      if (pa != pb) crossings.emplace_back(crossingVertex(c, a, b), pb);
    }
    if (crossings.empty()) return;
    std::size_t first = 0;
    while (!crossings[first].second) ++first;
    for (std::size_t k = 0; k < crossings.size(); k += 2)
      segments.push_back({crossings[(first + k) % crossings.size()].first, crossings[(first + k + 1) % crossings.size()].first});
  }

  void transitionCell(const Eigen::Vector3i& c) {
    // Every sample the cell has must be observed (corners were checked by the caller).
    std::vector<Segment> segments;
    std::vector<Eigen::Vector3i> ring;
    for (int axis = 0; axis < 3; ++axis)
      for (int side = 0; side < 2; ++side) {
        const int b = (axis + 1) % 3, d = (axis + 2) % 3;
        auto at = [&](int u, int v) {
          Eigen::Vector3i q;
          q[axis] = 2 * side;
          q[b] = u;
          q[d] = v;
          return q;
        };
        // Counter-clockwise about +axis; the lower face is seen from -axis: reversed.
        auto orient = [&](std::vector<Eigen::Vector3i>& r) {
          if (side == 0) std::reverse(r.begin(), r.end());
        };
        if (cellSample(c, at(1, 1))) {  // shared with a refined cell: four fine squares
          for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 2; ++i) {
              ring = {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)};
              orient(ring);
              polygonContour(c, ring, segments);
            }
          continue;
        }
        ring.clear();
        const int u[8] = {0, 1, 2, 2, 2, 1, 0, 0}, v[8] = {0, 0, 0, 1, 2, 2, 2, 1};
        for (int k = 0; k < 8; ++k)
          if (cellSample(c, at(u[k], v[k]))) ring.push_back(at(u[k], v[k]));
        orient(ring);
        polygonContour(c, ring, segments);
      }
    if (segments.empty()) return;
    // Chain the segments into loops: on a closed contour each vertex starts one segment
    // and ends one.
    std::vector<bool> used(segments.size(), false);
    int loop_number = 0;
    std::vector<std::uint32_t> loop;
    for (std::size_t s0 = 0; s0 < segments.size(); ++s0) {
      if (used[s0]) continue;
      loop.clear();
      std::size_t s = s0;
      bool closed = false;
      while (!used[s]) {
        used[s] = true;
        loop.push_back(segments[s].from);
        const std::uint32_t next = segments[s].to;
        if (next == segments[s0].from) {
          closed = true;
          break;
        }
        std::size_t k = 0;
        while (k < segments.size() && (used[k] || segments[k].from != next)) ++k;
        if (k == segments.size()) break;
        s = k;
      }
      // Every face's contour is closed and each vertex joins two faces, so loops close; an
      // open chain would mean inconsistent samples, and is left out rather than patched.
      if (!closed) continue;
      fillLoop(c, loop, loop_number++);
    }
  }

  /// Triangles over one contour loop, wound so that their normals face the positive side
  /// (the loop runs the other way round).
  void fillLoop(const Eigen::Vector3i& c, std::vector<std::uint32_t>& loop, int loop_number) {
    std::reverse(loop.begin(), loop.end());
    const std::size_t m = loop.size();
    auto pos = [&](std::uint32_t v) -> Eigen::Vector3f { return out_.vertices[v].getVector3fMap(); };
    auto tri = [&](std::uint32_t a, std::uint32_t b, std::uint32_t d) {
      addTriangle({a, b, d}, nearestSample(c, (pos(a) + pos(b) + pos(d)) / 3.0f));
    };
    if (m < 3) return;
    if (m == 3) {
      tri(loop[0], loop[1], loop[2]);
    } else if (m == 4) {
      if ((pos(loop[0]) - pos(loop[2])).squaredNorm() <= (pos(loop[1]) - pos(loop[3])).squaredNorm()) {
        tri(loop[0], loop[1], loop[2]);
        tri(loop[0], loop[2], loop[3]);
      } else {
        tri(loop[1], loop[2], loop[3]);
        tri(loop[1], loop[3], loop[0]);
      }
    } else if (loop_number < 8) {
      Eigen::Vector3f centre = Eigen::Vector3f::Zero();
      for (std::uint32_t v : loop) centre += pos(v);
      centre /= static_cast<float>(m);
      const std::uint64_t key = edgeKey(coarse_base_ + c, loop_number & 3) | (loop_number < 4 ? kCentreKind : kCentreKind | kFineKind);
      const std::uint32_t mid = addVertex(key, centre.cast<double>(), nearestSample(c, centre));
      for (std::size_t i = 0; i < m; ++i) tri(mid, loop[i], loop[(i + 1) % m]);
    } else {
      for (std::size_t i = 1; i + 1 < m; ++i) tri(loop[0], loop[i], loop[i + 1]);
    }
  }

  /// The cell's sample (corner, split-edge midpoint or fine face centre) nearest to p.
  const Sample& nearestSample(const Eigen::Vector3i& c, const Eigen::Vector3f& p) const {
    const Sample* best = nullptr;
    float best_d = 0;
    for (int k = 0; k < 27; ++k) {
      const Eigen::Vector3i q(k % 3, (k / 3) % 3, k / 9);
      if (q == Eigen::Vector3i(1, 1, 1)) continue;
      const Sample* s = cellSample(c, q);
      if (!s) continue;
      const Eigen::Vector3f at = ((fine_base_ + 2 * c + q).cast<float>().array() + 1.0f) * static_cast<float>(h_);
      const float d = (at - p).squaredNorm();
      if (!best || d < best_d) {
        best = s;
        best_d = d;
      }
    }
    return *best;
  }

  const SemanticMap& map_;
  const BlockIndex index_;
  const ColourTable& colours_;
  const MesherParams& params_;
  BlockMesh& out_;
  const Eigen::Vector3i coarse_base_, fine_base_;
  const double vs_, h_;
  std::vector<Sample> fine_, point_;
  std::vector<std::uint8_t> refined_;
  std::unordered_map<std::uint64_t, std::uint32_t> vertex_of_;
};

}  // namespace

std::uint64_t fineEdgeKey(const Eigen::Vector3i& u, int axis) { return edgeKey(u, axis) | kFineKind; }

bool nearFineLevel(const SemanticMap& map, const BlockIndex& index) {
  const SemanticMap* fine = map.fine();
  if (!fine || fine->blockCount() == 0) return false;
  for (int z = -1; z <= 2; ++z)
    for (int y = -1; y <= 2; ++y)
      for (int x = -1; x <= 2; ++x)
        if (fine->find(2 * index + BlockIndex(x, y, z))) return true;
  return false;
}

bool hasFineBlocks(const SemanticMap& map, const BlockIndex& index) {
  const SemanticMap* fine = map.fine();
  if (!fine || fine->blockCount() == 0) return false;
  for (int d = 0; d < 8; ++d)
    if (fine->find(2 * index + BlockIndex(d & 1, (d >> 1) & 1, (d >> 2) & 1))) return true;
  return false;
}

void meshBlockAcrossLevels(const SemanticMap& map, const BlockIndex& index, const ColourTable& colours,
                           const MesherParams& params, BlockMesh& out) {
  AcrossLevels(map, index, colours, params, out).run();
}

}  // namespace semesh::mc
