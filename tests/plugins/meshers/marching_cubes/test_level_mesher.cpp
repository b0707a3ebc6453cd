// Marching cubes across the map's two levels (class-adaptive resolution): the fine and the
// coarse level meet without holes, the fine level is where the detail comes from, and
// the rule the transition cells follow is the one VTK's case table follows.
#include <cmath>
#include <iostream>
#include <map>
#include <random>
#include <set>
#include <vector>

#include <gtest/gtest.h>
#include <vtkMarchingCubesTriangleCases.h>

#include "analytic_map.hpp"
#include "stage_factory.hpp"

using namespace semesh;
using semesh::test::box;
using semesh::test::fill;
using semesh::test::sphere;

namespace {

std::unique_ptr<Mesher> makeMesher() {
  return test::makeStage<Mesher>(StageKind::Mesher, "marching_cubes", "{update_every: 1, remesh_tolerance_voxels: 0}");
}

/// Closed and (with `winding`) consistently wound: every undirected edge in exactly two
/// faces, every directed edge in one; no two vertices at one position; no degenerate face.
void expectClosedAndOriented(const SemanticMesh& m, bool winding = true) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> undirected, directed;
  std::size_t degenerate = 0;
  for (const auto& f : m.faces) {
    degenerate += f[0] == f[1] || f[1] == f[2] || f[0] == f[2];
    for (int k = 0; k < 3; ++k) {
      ++undirected[std::minmax(f[k], f[(k + 1) % 3])];
      ++directed[{f[k], f[(k + 1) % 3]}];
    }
  }
  std::size_t open = 0, flipped = 0;
  for (const auto& [e, n] : undirected) open += n != 2;
  for (const auto& [e, n] : directed) flipped += n != 1;
  EXPECT_EQ(open, 0u) << "of " << undirected.size() << " edges";
  if (winding) {
    EXPECT_EQ(flipped, 0u) << "directed edges used twice (inconsistent winding)";
  }
  EXPECT_EQ(degenerate, 0u);
  std::set<std::tuple<float, float, float>> positions;
  for (const auto& v : m.vertices) positions.insert({v.x, v.y, v.z});
  EXPECT_EQ(positions.size(), m.vertices.size()) << "duplicate vertices";
}

BlockIndexSet allBlocks(const SemanticMap& map) {
  BlockIndexSet all;
  for (const BlockIndex& b : map.blockIndices()) all.insert(b);
  return all;
}

/// Fills the fine level over the coarse blocks `coarse` (each is 2 x 2 x 2 fine blocks).
void fillFine(SemanticMap& map, const test::Sdf& f, const std::vector<BlockIndex>& coarse, double mu) {
  SemanticMap& fine = map.enableFine();
  for (const BlockIndex& b : coarse) {
    // Fine points 2v of the block's coarse points v, and the midpoints above them.
    const VoxelIndex first = 2 * b * SemanticMap::kBlockEdge;
    fill(fine, f, fine.voxelCenter(first), fine.voxelCenter(first + VoxelIndex::Constant(2 * SemanticMap::kBlockEdge - 1)), mu);
  }
}

SemanticMesh meshOf(const SemanticMap& map) {
  auto mc = makeMesher();
  RunReport report;
  mc->start(report);
  mc->update(map, allBlocks(map));
  return mc->mesh();
}

/// Area of the mesh's faces whose vertices all lie at distance > tol from the surface f.
[[maybe_unused]] double areaFartherThan(const SemanticMesh& m, const test::Sdf& f, double tol) {
  double area = 0;
  for (const auto& face : m.faces) {
    const Eigen::Vector3d a = m.vertices[face[0]].getVector3fMap().cast<double>(),
                          b = m.vertices[face[1]].getVector3fMap().cast<double>(),
                          c = m.vertices[face[2]].getVector3fMap().cast<double>();
    if (std::abs(f(a)) > tol && std::abs(f(b)) > tol && std::abs(f(c)) > tol) area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

}  // namespace

TEST(LevelMesher, VtkCasesCutOffEachPositiveCornerOfAnAmbiguousFace) {
  // The transition cells join a face's crossings around its positive runs; the ordinary
  // cells beside them use VTK's table, so the table must do the same on every face.
  const int corner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  const int edge[12][2] = {{0, 1}, {1, 2}, {3, 2}, {0, 3}, {4, 5}, {5, 6}, {7, 6}, {4, 7}, {0, 4}, {1, 5}, {3, 7}, {2, 6}};
  const vtkMarchingCubesTriangleCases* cases = vtkMarchingCubesTriangleCases::GetCases();
  int ambiguous = 0;
  for (int code = 1; code < 255; ++code) {
    std::map<std::pair<int, int>, int> uses;  // triangle edges (as pairs of cube edges)
    for (const int* e = cases[code].edges; *e >= 0; e += 3)
      for (int k = 0; k < 3; ++k) ++uses[std::minmax(e[k], e[(k + 1) % 3])];
    for (int axis = 0; axis < 3; ++axis)
      for (int side = 0; side < 2; ++side) {
        std::vector<int> positive;
        for (int c = 0; c < 8; ++c)
          if (corner[c][axis] == side && ((code >> c) & 1)) positive.push_back(c);
        if (positive.size() != 2) continue;
        int differ = 0;
        for (int k = 0; k < 3; ++k) differ += corner[positive[0]][k] != corner[positive[1]][k];
        if (differ != 2) continue;  // two positive corners side by side: not ambiguous
        ++ambiguous;
        // The face's contour: triangle edges used once, between two edges of this face.
        auto onFace = [&](int e) { return corner[edge[e][0]][axis] == side && corner[edge[e][1]][axis] == side; };
        int cut_off_positive = 0, segments = 0;
        for (const auto& [pair, n] : uses) {
          if (n != 1 || !onFace(pair.first) || !onFace(pair.second)) continue;
          ++segments;
          for (int a : edge[pair.first])
            for (int b : edge[pair.second])
              if (a == b && ((code >> a) & 1)) ++cut_off_positive;
        }
        EXPECT_EQ(segments, 2) << "case " << code;
        EXPECT_EQ(cut_off_positive, 2) << "case " << code << " face " << axis << side;
      }
  }
  EXPECT_EQ(ambiguous, 192);
}

TEST(LevelMesher, FineLatticeContainsTheCoarseOne) {
  SemanticMap map(0.1);
  const SemanticMap& fine = map.enableFine();
  EXPECT_DOUBLE_EQ(fine.voxelSize(), 0.05);
  for (const VoxelIndex& v : {VoxelIndex(0, 0, 0), VoxelIndex(-3, 5, 17), VoxelIndex(-1, -1, -1)}) {
    EXPECT_TRUE(fine.voxelCenter(2 * v).isApprox(map.voxelCenter(v), 1e-12));
    EXPECT_EQ(fine.voxelIndexOf(map.voxelCenter(v)), 2 * v);
  }
}

TEST(LevelMesher, SphereHalfRefinedIsClosedAndAccurateOnBothLevels) {
  const double vs = 0.1, r = 0.93;
  const Eigen::Vector3d c(0.013, -0.021, 0.037);
  auto f = [&](const Eigen::Vector3d& p) { return sphere(p, c, r); };
  SemanticMap map(vs);
  fill(map, f, c.array() - 1.3, c.array() + 1.3, 0.3);
  // The fine level over the blocks with x >= 0 and one block below: the level boundary
  // crosses the sphere on planes of both orientations.
  std::vector<BlockIndex> refined;
  for (const BlockIndex& b : map.blockIndices())
    if (b.x() >= 0 || (b.x() == -1 && b.y() == 0 && b.z() == 0)) refined.push_back(b);
  fillFine(map, f, refined, 0.3);
  const SemanticMesh m = meshOf(map);
  ASSERT_GT(m.faces.size(), 2000u);
  expectClosedAndOriented(m);
  double worst = 0;
  std::size_t inward = 0, fine_faces = 0;
  for (const auto& v : m.vertices) worst = std::max(worst, std::abs(f(v.getVector3fMap().cast<double>())));
  for (const auto& face : m.faces) {
    const Eigen::Vector3f a = m.vertices[face[0]].getVector3fMap(), b = m.vertices[face[1]].getVector3fMap(),
                          d = m.vertices[face[2]].getVector3fMap();
    const Eigen::Vector3f centroid = (a + b + d) / 3.0f;
    inward += (b - a).cross(d - a).dot(centroid - c.cast<float>()) <= 0;
    fine_faces += (b - a).cross(d - a).norm() < 0.5f * vs * vs * 0.25f && centroid.x() > 0.3f;
  }
  EXPECT_LT(worst, vs / 10);
  EXPECT_EQ(inward, 0u);
  EXPECT_GT(fine_faces, 1000u) << "the refined half is meshed at the fine level";
}

TEST(LevelMesher, ThinPostBeforeAWallIsClosedAndTheFineLevelResolvesIt) {
  // A wall slab and a 12 cm post 20 cm in front of it, both closed; the fine level over
  // the post's blocks only, so the level boundary cuts the wall and the post.
  const double vs = 0.1;
  auto wall = [](const Eigen::Vector3d& p) { return box(p - Eigen::Vector3d(0.0, 0.63, 0.0), Eigen::Vector3d(1.51, 0.17, 1.23)); };
  auto post = [](const Eigen::Vector3d& p) { return box(p - Eigen::Vector3d(0.12, 0.21, 0.03), Eigen::Vector3d(0.06, 0.06, 0.91)); };
  auto scene = [&](const Eigen::Vector3d& p) { return std::min(wall(p), post(p)); };
  SemanticMap coarse_only(vs), map(vs);
  for (SemanticMap* m : {&coarse_only, &map}) fill(*m, scene, Eigen::Vector3d(-1.9, -0.5, -1.6), Eigen::Vector3d(1.9, 1.2, 1.6), 0.3);
  std::vector<BlockIndex> refined;
  for (const BlockIndex& b : map.blockIndices()) {
    const Eigen::Vector3d centre = (b.cast<double>().array() + 0.5) * map.blockSize();
    if (std::abs(centre.x() - 0.12) < 0.5 && std::abs(centre.y() - 0.21) < 0.5 && std::abs(centre.z()) < 1.0) refined.push_back(b);
  }
  ASSERT_FALSE(refined.empty());
  fillFine(map, scene, refined, 0.15);
  const SemanticMesh two = meshOf(map), one = meshOf(coarse_only);
  expectClosedAndOriented(two);
  expectClosedAndOriented(one);
  // The post's surface, away from its ends and from the wall: how far the mesh's
  // vertices there lie from it.
  auto post_error = [&](const SemanticMesh& m) {
    double sum = 0, worst = 0;
    std::size_t n = 0;
    for (const auto& v : m.vertices) {
      const Eigen::Vector3d p = v.getVector3fMap().cast<double>();
      if (!(post(p) < 0.1 && wall(p) > 0.1 && std::abs(p.z()) < 0.7)) continue;
      sum += post(p) * post(p);
      worst = std::max(worst, std::abs(post(p)));
      ++n;
    }
    return std::make_tuple(std::sqrt(sum / std::max<std::size_t>(n, 1)), worst, n);
  };
  const auto [rms_two, worst_two, n_two] = post_error(two);
  const auto [rms_one, worst_one, n_one] = post_error(one);
  std::cout << "post: fine rms " << rms_two << " worst " << worst_two << " n " << n_two << "; coarse rms " << rms_one
            << " worst " << worst_one << " n " << n_one << "\n";
  EXPECT_GT(n_two, 2 * n_one);
  EXPECT_LT(rms_two, 0.5 * rms_one);
  EXPECT_LT(worst_two, 0.5 * worst_one);
}

TEST(LevelMesher, RandomFieldsAndRandomRefinementStayClosed) {
  // A field with features of a few voxels (ambiguous faces in plenty), cut to a ball so
  // that its zero set is closed, refined over random blocks: every transition case.
  // Winding is not checked: on features this small the cells' gradient, which winds the
  // ordinary cells' triangles, is not the surface's normal (already so with one level).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 12; ++trial) {
    std::vector<Eigen::Vector4d> waves;
    for (int k = 0; k < 6; ++k) waves.emplace_back(6 * u(rng), 6 * u(rng), 6 * u(rng), 3 * u(rng));
    auto f = [&](const Eigen::Vector3d& p) {
      double s = 0.15;
      for (const auto& w : waves) s += 0.12 * std::sin(w.head<3>().dot(p) + w[3]);
      return std::max(s, p.norm() - 1.0);
    };
    SemanticMap map(0.1);
    fill(map, f, Eigen::Vector3d::Constant(-1.3), Eigen::Vector3d::Constant(1.3), 0.3);
    std::vector<BlockIndex> refined;
    for (const BlockIndex& b : map.blockIndices())
      if (rng() % 3 == 0) refined.push_back(b);
    SCOPED_TRACE("trial " + std::to_string(trial));
    fillFine(map, f, refined, 0.3);
    const SemanticMesh m = meshOf(map);
    ASSERT_GT(m.faces.size(), 500u);
    expectClosedAndOriented(m, false);
  }
}

TEST(LevelMesher, IncrementalRefinementEqualsAFullExtraction) {
  const double vs = 0.1;
  auto f = [&](const Eigen::Vector3d& p) { return sphere(p, Eigen::Vector3d(0.02, 0.01, -0.03), 0.71); };
  SemanticMap map(vs);
  auto inc = makeMesher();
  RunReport report;
  inc->start(report);
  inc->update(map, fill(map, f, Eigen::Vector3d::Constant(-1.1), Eigen::Vector3d::Constant(1.1), 0.3));
  inc->mesh();
  // Refine one block later: the mesher hears of that block only.
  fillFine(map, f, {BlockIndex(0, 0, 0)}, 0.3);
  inc->update(map, BlockIndexSet{BlockIndex(0, 0, 0)});
  const SemanticMesh& a = inc->mesh();
  const SemanticMesh b = meshOf(map);
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_EQ(a.faces, b.faces);
  EXPECT_EQ(a.face_label, b.face_label);
  expectClosedAndOriented(a);
}
