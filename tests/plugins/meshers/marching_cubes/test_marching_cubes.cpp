// Marching cubes on analytic signed distance fields: accuracy, watertightness, outward
// normals, labels, incremental = full extraction, and the clean-ups.
#include <functional>
#include <map>
#include <set>

#include <gtest/gtest.h>

#include "analytic_map.hpp"
#include "stage_factory.hpp"

using namespace semesh;
using semesh::test::box;
using semesh::test::fill;
using semesh::test::sphere;

namespace {

/// A mesher that meshes every change of every scan, unless `yaml` says otherwise.
std::unique_ptr<Mesher> makeMesher(const std::string& yaml = "{update_every: 1, remesh_tolerance_voxels: 0}") {
  return test::makeStage<Mesher>(StageKind::Mesher, "marching_cubes", yaml);
}

std::vector<std::tuple<float, float, float>> positions(const SemanticMesh& m) {
  std::vector<std::tuple<float, float, float>> out;
  for (const auto& v : m.vertices) out.emplace_back(v.x, v.y, v.z);
  return out;
}

/// Every undirected edge in exactly two faces, and no two vertices at one position.
void expectWatertight(const SemanticMesh& m) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k) ++edges[std::minmax(f[k], f[(k + 1) % 3])];
  std::size_t bad = 0;
  for (const auto& [e, n] : edges) bad += n != 2;
  EXPECT_EQ(bad, 0u) << "of " << edges.size() << " edges";
  std::set<std::tuple<float, float, float>> positions;
  for (const auto& v : m.vertices) positions.insert({v.x, v.y, v.z});
  EXPECT_EQ(positions.size(), m.vertices.size()) << "duplicate vertices";
}

}  // namespace

TEST(MarchingCubes, SphereIsAccurateWatertightAndFacesOutwards) {
  const double vs = 0.1, r = 0.73;
  const Eigen::Vector3d c(0.013, -0.021, 0.037);
  SemanticMap map(vs);
  const BlockIndexSet changed = fill(map, [&](const Eigen::Vector3d& p) { return sphere(p, c, r); }, c.array() - 1.2, c.array() + 1.2, 0.3);
  auto mc = makeMesher();
  RunReport report;
  mc->start(report);
  mc->update(map, changed);
  const SemanticMesh& m = mc->mesh();
  ASSERT_GT(m.faces.size(), 1000u);
  double worst = 0;
  std::size_t inward = 0;
  for (const auto& v : m.vertices) {
    const Eigen::Vector3d p(v.x, v.y, v.z);
    worst = std::max(worst, std::abs((p - c).norm() - r));
    if (Eigen::Vector3d(v.normal_x, v.normal_y, v.normal_z).dot(p - c) <= 0) ++inward;
  }
  EXPECT_LT(worst, vs / 10);
  EXPECT_EQ(inward, 0u);
  expectWatertight(m);
}

TEST(MarchingCubes, BoxFacesAreExactAwayFromItsEdges) {
  const double vs = 0.1;
  const Eigen::Vector3d half(0.61, 0.43, 0.37);
  SemanticMap map(vs);
  const BlockIndexSet changed = fill(map, [&](const Eigen::Vector3d& p) { return box(p, half); }, Eigen::Vector3d::Constant(-1.2), Eigen::Vector3d::Constant(1.2), 0.3);
  auto mc = makeMesher();
  RunReport report;
  mc->start(report);
  mc->update(map, changed);
  const SemanticMesh& m = mc->mesh();
  ASSERT_GT(m.faces.size(), 500u);
  double worst_face = 0, worst_all = 0;
  for (const auto& v : m.vertices) {
    const Eigen::Vector3d p(v.x, v.y, v.z);
    const double d = std::abs(box(p, half));
    worst_all = std::max(worst_all, d);
    // Away from the box's edges (within a voxel of two faces), the field is linear.
    const Eigen::Vector3d q = (p.cwiseAbs() - half).cwiseAbs();
    int near_faces = 0;
    for (int k = 0; k < 3; ++k) near_faces += q[k] < 1.5 * vs;
    if (near_faces <= 1) worst_face = std::max(worst_face, d);
  }
  EXPECT_LT(worst_face, vs / 10);
  EXPECT_LT(worst_all, vs / 2);
  expectWatertight(m);
}

TEST(MarchingCubes, TrianglesCarryTheClassAndInstanceOfTheirSide) {
  const double vs = 0.1;
  SemanticMap map(vs);
  const BlockIndexSet changed = fill(map, [&](const Eigen::Vector3d& p) { return sphere(p, Eigen::Vector3d(0.01, 0.02, 0.03), 0.8); }, Eigen::Vector3d::Constant(-1.2), Eigen::Vector3d::Constant(1.2), 0.3);
  auto mc = makeMesher();
  RunReport report;
  mc->start(report);
  mc->update(map, changed);
  const SemanticMesh& m = mc->mesh();
  std::size_t checked = 0, wrong = 0;
  for (std::size_t i = 0; i < m.faces.size(); ++i) {
    double cx = 0;
    for (std::uint32_t k : m.faces[i]) cx += m.vertices[k].x / 3.0;
    if (std::abs(cx) < vs) continue;
    ++checked;
    const std::uint16_t want = cx < 0 ? 1 : 2;
    wrong += m.face_label[i] != want || m.face_instance[i] != 10u + want;
  }
  EXPECT_GT(checked, 500u);
  EXPECT_EQ(wrong, 0u);
  for (const auto& v : m.vertices)
    if (std::abs(v.x) > vs) {
      EXPECT_EQ(v.label, v.x < 0 ? 1 : 2);
    }
}

TEST(MarchingCubes, IncrementalUpdatesEqualAFullExtraction) {
  const double vs = 0.1;
  SemanticMap map(vs);
  auto inc = makeMesher();
  RunReport report;
  inc->start(report);
  inc->update(map, fill(map, [&](const Eigen::Vector3d& p) { return sphere(p, Eigen::Vector3d(0.0, 0.0, 0.0), 0.7); }, Eigen::Vector3d::Constant(-1.1), Eigen::Vector3d::Constant(1.1), 0.3));
  inc->mesh();
  // A second object next to the first, sharing blocks with it.
  inc->update(map, fill(map, [&](const Eigen::Vector3d& p) { return sphere(p, Eigen::Vector3d(1.35, 0.2, 0.1), 0.45); }, Eigen::Vector3d(0.7, -0.5, -0.5), Eigen::Vector3d(2.0, 0.9, 0.8), 0.3));
  const SemanticMesh& a = inc->mesh();
  auto full = makeMesher();
  full->start(report);
  BlockIndexSet all;
  for (const BlockIndex& b : map.blockIndices()) all.insert(b);
  full->update(map, all);
  const SemanticMesh& b = full->mesh();
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_EQ(a.faces, b.faces);
  EXPECT_EQ(a.face_label, b.face_label);
  for (std::size_t i = 0; i < a.vertices.size(); ++i) {
    EXPECT_EQ(a.vertices[i].x, b.vertices[i].x);
    EXPECT_EQ(a.vertices[i].y, b.vertices[i].y);
    EXPECT_EQ(a.vertices[i].z, b.vertices[i].z);
  }
  expectWatertight(a);
}

TEST(MarchingCubes, EmptyMapGivesAnEmptyMesh) {
  SemanticMap map(0.1);
  auto mc = makeMesher();
  RunReport report;
  mc->start(report);
  mc->update(map, {});
  EXPECT_TRUE(mc->mesh().empty());
  BlockIndexSet ghost{BlockIndex(3, 3, 3)};  // a changed block that is not in the map
  mc->update(map, ghost);
  EXPECT_TRUE(mc->mesh().empty());
}

TEST(MarchingCubes, SmallComponentsAreDroppedAndDecimationKeepsLabels) {
  const double vs = 0.1;
  SemanticMap map(vs);
  BlockIndexSet changed = fill(map, [&](const Eigen::Vector3d& p) { return std::min(sphere(p, Eigen::Vector3d(0.01, 0.02, 0.03), 0.8), sphere(p, Eigen::Vector3d(2.0, 0.0, 0.0), 0.12)); },
                               Eigen::Vector3d::Constant(-1.2), Eigen::Vector3d(2.5, 1.2, 1.2), 0.3);
  auto plain = makeMesher();
  auto cleaned = makeMesher("{update_every: 1, min_component_triangles: 100}");
  auto decimated = makeMesher("{update_every: 1, min_component_triangles: 100, decimate: 0.3}");
  RunReport report;
  for (auto* m : {plain.get(), cleaned.get(), decimated.get()}) {
    m->start(report);
    m->update(map, changed);
  }
  const std::size_t n_plain = plain->mesh().faces.size(), n_clean = cleaned->mesh().faces.size();
  EXPECT_LT(n_clean, n_plain);
  for (const auto& v : cleaned->mesh().vertices) EXPECT_LT(v.x, 1.5f);  // the small sphere went
  const SemanticMesh& d = decimated->mesh();
  EXPECT_LT(d.faces.size(), n_clean * 6 / 10);
  EXPECT_GT(d.faces.size(), n_clean / 10);
  for (std::size_t i = 0; i < d.faces.size(); ++i) {
    double cx = 0;
    for (std::uint32_t k : d.faces[i]) cx += d.vertices[k].x / 3.0;
    if (std::abs(cx) > 2 * vs) {
      EXPECT_EQ(d.face_label[i], cx < 0 ? 1 : 2);
    }
  }
}

TEST(MarchingCubes, WithToleranceAndUpdatePeriodTheEndOfARunStillMeshesEveryChange) {
  // Mesh every 2nd scan; changes under a tenth of a voxel wait. After finish() the mesh
  // must be exactly a full extraction of the final map.
  const double vs = 0.1;
  SemanticMap map(vs);
  auto lazy = makeMesher("{update_every: 2, remesh_tolerance_voxels: 0.1}");
  RunReport report;
  lazy->start(report);
  for (int k = 0; k < 7; ++k) {
    const double r = 0.6 + 0.002 * k;  // the surface creeps by a fraction of the tolerance
    lazy->update(map, fill(map, [&](const Eigen::Vector3d& p) { return sphere(p, Eigen::Vector3d(0.02, 0.01, 0.0), r); }, Eigen::Vector3d::Constant(-1.0), Eigen::Vector3d::Constant(1.0), 0.3));
  }
  EXPECT_GT(report.counter("mesher.blocks_within_tolerance"), 0);
  lazy->finish();
  auto full = makeMesher();
  full->start(report);
  BlockIndexSet all;
  for (const BlockIndex& b : map.blockIndices()) all.insert(b);
  full->update(map, all);
  ASSERT_FALSE(full->mesh().empty());
  EXPECT_EQ(lazy->mesh().faces, full->mesh().faces);
  EXPECT_EQ(positions(lazy->mesh()), positions(full->mesh()));
}

TEST(MarchingCubes, BlockMeshesAddUpToTheWholeMeshAndNameWhatChanged) {
  SemanticMap map(0.1);
  auto mc = makeMesher("{update_every: 2}");
  RunReport report;
  mc->start(report);
  const auto ball = [&](const Eigen::Vector3d& p) { return sphere(p, Eigen::Vector3d(0.05, 0.0, 0.0), 0.6); };
  mc->update(map, fill(map, ball, Eigen::Vector3d::Constant(-1.0), Eigen::Vector3d::Constant(1.0), 0.3));
  EXPECT_TRUE(mc->lastRemeshed().empty()) << "the first of two scans meshes nothing";
  mc->update(map, {});
  const std::vector<BlockIndex> remeshed = mc->lastRemeshed();
  ASSERT_FALSE(remeshed.empty());
  std::size_t triangles = 0, blocks_with_triangles = 0;
  SemanticMesh part;
  for (const BlockIndex& b : map.blockIndices())
    if (mc->blockMesh(b, part)) {
      ++blocks_with_triangles;
      triangles += part.faces.size();
      EXPECT_EQ(part.face_label.size(), part.faces.size());
      for (const auto& f : part.faces)
        for (std::uint32_t i : f) ASSERT_LT(i, part.vertices.size());
      EXPECT_NE(std::find(remeshed.begin(), remeshed.end(), b), remeshed.end()) << "a meshed block not named as changed";
    }
  EXPECT_GE(blocks_with_triangles, 8u);
  EXPECT_EQ(triangles, mc->mesh().faces.size());
  EXPECT_FALSE(mc->blockMesh(BlockIndex(40, 40, 40), part));
  EXPECT_TRUE(part.faces.empty());
}
