// Exact point-to-triangle distances (`semesh eval mesh --distance surface`): the closest
// point on a triangle region by region, the grid search against brute force, the metrics
// on cases with known answers, and the whole command against Open3D's RaycastingScene.
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "semesh/eval/mesh_metrics.hpp"
#include "semesh/errors.hpp"
#include "semesh/util/ply.hpp"
#include "semesh/eval/surface_distance.hpp"
#include "test_support.hpp"

using namespace semesh;
using semesh::test::runCommand;
using semesh::test::TempDir;

namespace {

/// The closest point by brute force: a fine barycentric grid over the triangle.
double bruteDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  double best = INFINITY;
  const int n = 400;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; i + j <= n; ++j) {
      const double u = static_cast<double>(i) / n, v = static_cast<double>(j) / n;
      best = std::min(best, (a + u * (b - a) + v * (c - a) - p).norm());
    }
  return best;
}

MeshVertex vertexAt(float x, float y, float z) {
  MeshVertex v;
  v.x = x;
  v.y = y;
  v.z = z;
  return v;
}

/// A square [x0, x1] x [0, 1] at height z as a grid of 2 n^2 triangles, class `label`.
void addSquare(SemanticMesh& m, float x0, float x1, float z, int n, std::uint16_t label) {
  const auto base = static_cast<std::uint32_t>(m.vertices.size());
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.vertices.push_back(vertexAt(x0 + (x1 - x0) * i / n, static_cast<float>(j) / n, z));
  auto at = [&](int i, int j) { return base + static_cast<std::uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.faces.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      m.faces.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
      m.face_label.push_back(label);
      m.face_label.push_back(label);
      m.face_instance.push_back(0);
      m.face_instance.push_back(0);
    }
}

}  // namespace

TEST(SurfaceDistance, ClosestPointInEveryRegionOfATriangle) {
  const Eigen::Vector3d a(0, 0, 0), b(2, 0, 0), c(0.5, 1.5, 0);
  // Above the face, beyond each vertex, beyond each edge, and off the plane.
  const std::vector<Eigen::Vector3d> queries{{0.6, 0.4, 0.3},  {-1, -1, 0.2}, {3, -0.5, 0},  {0.5, 2.5, -0.4}, {1, -1, 0.1},
                                             {1.6, 1.0, 0.2}, {-0.5, 0.8, 0}, {0.7, 0.5, -2}, {2, 0, 0}};
  for (const Eigen::Vector3d& q : queries) {
    SCOPED_TRACE(q.transpose());
    const Eigen::Vector3d cp = eval::closestPointOnTriangle(q, a, b, c);
    EXPECT_NEAR((cp - q).norm(), bruteDistance(q, a, b, c), 5e-3);
    // The answer lies on the triangle: barycentric coordinates in [0, 1].
    Eigen::Matrix<double, 3, 2> E;
    E << b - a, c - a;
    const Eigen::Vector2d uv = E.colPivHouseholderQr().solve(cp - a);
    EXPECT_GE(uv.minCoeff(), -1e-9);
    EXPECT_LE(uv.sum(), 1 + 1e-9);
  }
  // A triangle without area (collinear corners) is its longest segment.
  const Eigen::Vector3d cp = eval::closestPointOnTriangle({1, 1, 0}, {0, 0, 0}, {1, 0, 0}, {2, 0, 0});
  EXPECT_NEAR((cp - Eigen::Vector3d(1, 0, 0)).norm(), 0, 1e-12);
}

TEST(SurfaceDistance, GridSearchEqualsBruteForce) {
  // Triangles of very different sizes (as a ground truth's long wall quads beside small
  // facets), queries near and far.
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-3, 3), s(0.01f, 2.5f);
  std::vector<Eigen::Vector3f> v;
  std::vector<Eigen::Vector3i> f;
  for (int t = 0; t < 300; ++t) {
    const Eigen::Vector3f o(u(rng), u(rng), u(rng));
    const float size = t % 10 == 0 ? 4 * s(rng) : 0.1f * s(rng);
    for (int k = 0; k < 3; ++k) v.push_back(o + size * Eigen::Vector3f(u(rng), u(rng), u(rng)) / 3);
    f.emplace_back(3 * t, 3 * t + 1, 3 * t + 2);
  }
  f.emplace_back(0, 1, 99999);  // out of range: skipped, counted
  const eval::TriangleSurface surface(v, f);
  EXPECT_EQ(surface.faceCount(), 300u);
  EXPECT_EQ(surface.skippedFaces(), 1u);
  for (int q = 0; q < 2000; ++q) {
    const Eigen::Vector3f p(1.3f * u(rng), 1.3f * u(rng), 1.3f * u(rng));
    double best = INFINITY;
    std::uint32_t best_face = 0;
    for (std::size_t t = 0; t < 300; ++t) {
      const double d = (eval::closestPointOnTriangle(p.cast<double>(), v[3 * t].cast<double>(), v[3 * t + 1].cast<double>(),
                                                     v[3 * t + 2].cast<double>()) - p.cast<double>()).norm();
      if (d < best) best = d, best_face = static_cast<std::uint32_t>(t);
    }
    const auto hit = surface.closest(p, 10.0f);
    ASSERT_NEAR(hit.distance, best, 1e-5) << "query " << q;
    const Eigen::Vector3i& t = f[hit.face];
    EXPECT_NEAR((eval::closestPointOnTriangle(p.cast<double>(), v[t[0]].cast<double>(), v[t[1]].cast<double>(), v[t[2]].cast<double>()) -
                 p.cast<double>()).norm(), best, 1e-5) << "the reported face is one at that distance (query " << q << ", brute force " << best_face << ")";
    // Within a radius smaller than the distance: nothing.
    if (best > 0.2) {
      EXPECT_TRUE(std::isinf(surface.closest(p, static_cast<float>(best) - 0.1f).distance));
    }
  }
}

TEST(SurfaceDistance, MetricsHaveNoSamplingFloor) {
  TempDir dir;
  // Ground truth: the unit square at z = 0, two large triangles, class 3. Reconstruction:
  // the half x < 0.5, finely triangulated, 2 cm above it.
  SemanticMesh gt, rec;
  addSquare(gt, 0, 1, 0, 1, 3);
  addSquare(rec, 0, 0.5f, 0.02f, 20, 3);
  writeSemanticMeshPly(dir.file("gt.ply"), gt);
  writeSemanticMeshPly(dir.file("rec.ply"), rec);
  eval::MeshEvalOptions o;
  o.samples = 20000;
  o.thresholds = {0.01, 0.03, 0.3};
  o.distance = eval::DistanceMode::Surface;
  const auto r = eval::evaluateMesh(rec, eval::loadGroundTruth(dir.file("gt.ply"), o.samples, o.seed), o, &gt);
  // Every reconstruction point is exactly 2 cm from the ground truth.
  EXPECT_NEAR(r.at_tau.acc_rmse, 0.02, 1e-6);
  EXPECT_NEAR(r.at_tau.acc_percent, 100.0, 1e-9);
  EXPECT_NEAR(r.by_threshold[0].acc_percent, 0.0, 1e-9);
  // Half the ground truth lies within 3 cm (2 cm straight below), the rest further: at
  // tau = 0.03 completeness is the covered area's share, within sampling noise.
  EXPECT_NEAR(r.by_threshold[1].comp_percent, 50.0 + 100.0 * std::sqrt(0.03 * 0.03 - 0.02 * 0.02), 1.5);
  EXPECT_EQ(r.by_class.count(3), 1u);
  EXPECT_EQ(r.gt_faces_skipped, 0u);
  // A ground-truth triangle with a NaN corner is left out and counted, not a crash.
  SemanticMesh broken = gt;
  broken.vertices.push_back(vertexAt(NAN, 0, 0));
  broken.faces.push_back({0, 1, static_cast<std::uint32_t>(broken.vertices.size() - 1)});
  broken.face_label.push_back(3);
  broken.face_instance.push_back(0);
  const auto rb = eval::evaluateMesh(rec, eval::loadGroundTruth(dir.file("gt.ply"), o.samples, o.seed), o, &broken);
  EXPECT_EQ(rb.gt_faces_skipped, 1u);
  EXPECT_NEAR(rb.at_tau.acc_rmse, 0.02, 1e-6);
  EXPECT_EQ(rb.toJson({})["gt_faces_skipped"], 1u);
  // The same samples measured to each other's points cannot get below the sampling's
  // floor: the point-to-point accuracy is well above 2 cm.
  o.distance = eval::DistanceMode::Points;
  const auto p = eval::evaluateMesh(rec, eval::loadGroundTruth(dir.file("gt.ply"), 500, o.seed), o);
  EXPECT_GT(p.at_tau.acc_rmse, 0.025);
  // Surface distances without a ground-truth mesh: a clear error.
  o.distance = eval::DistanceMode::Surface;
  EXPECT_THROW(eval::evaluateMesh(rec, eval::loadGroundTruth(dir.file("gt.ply"), 100, 1), o, nullptr), Error);
  EXPECT_THROW(eval::distanceModeFromString("triangles"), std::invalid_argument);
}

TEST(SurfaceDistance, CommandAgreesWithOpen3DsRaycastingScene) {
  TempDir dir;
  // A bumpy reconstruction over a flat ground truth with a step, both meshes.
  SemanticMesh gt, rec;
  addSquare(gt, 0, 1, 0, 2, 1);
  addSquare(gt, 1, 2, 0.3f, 2, 2);
  addSquare(rec, 0, 2, 0.0f, 40, 1);
  for (auto& vx : rec.vertices) vx.z = 0.03f * std::sin(9.0f * vx.x) * std::cos(7.0f * vx.y) + (vx.x > 1.05f ? 0.28f : 0.0f);
  writeSemanticMeshPly(dir.file("gt.ply"), gt);
  writeSemanticMeshPly(dir.file("rec.ply"), rec);
  const auto r = runCommand(std::string("'") + SEMESH_CLI + "' eval mesh --mesh " + dir.file("rec.ply") + " --gt " + dir.file("gt.ply") +
                            " --distance surface --samples 20000 --thresholds 0.01,0.03,0.1 --json " + dir.file("m.json") + " --samples-out " +
                            dir.file("samples"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("nearest triangle"), std::string::npos) << r.output;
  const nlohmann::json ours = nlohmann::json::parse(test::readFile(dir.file("m.json")));
  EXPECT_EQ(ours["distance"], "surface");
  const std::string script =
      "import json, sys, numpy as np, open3d as o3d\n"
      "def dist(cloud, mesh):\n"
      "  s = o3d.t.geometry.RaycastingScene()\n"
      "  s.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(o3d.io.read_triangle_mesh(mesh)))\n"
      "  x = np.asarray(o3d.io.read_point_cloud(cloud).points, dtype=np.float32)\n"
      "  return s.compute_distance(o3d.core.Tensor(x)).numpy()\n"
      "dr = dist(sys.argv[1], sys.argv[3]); dg = dist(sys.argv[2], sys.argv[4])\n"
      "out = []\n"
      "for tau in (0.01, 0.03, 0.1):\n"
      "  kr = dr[dr <= 1.0]; kg = dg[dg <= 1.0]; ir = kr[kr <= tau]; ig = kg[kg <= tau]\n"
      "  rmse = lambda d: float(np.sqrt(np.mean(d ** 2))) if len(d) else 0.0\n"
      "  out.append({'acc': 100.0 * len(ir) / len(kr), 'comp': 100.0 * len(ig) / len(kg), 'acc_rmse': rmse(ir), 'comp_rmse': rmse(ig)})\n"
      "print(json.dumps(out))\n";
  test::writeFile(dir.file("ref.py"), script);
  const std::string py = test::pythonWith("open3d");
  const auto ref_run = runCommand(py + " " + dir.file("ref.py") + " " + dir.file("samples/reconstruction.ply") + " " +
                                  dir.file("samples/ground_truth.ply") + " " + dir.file("gt.ply") + " " + dir.file("rec.ply"));
  ASSERT_EQ(ref_run.exit_code, 0) << ref_run.output;
  const nlohmann::json ref = nlohmann::json::parse(ref_run.output.substr(ref_run.output.rfind('[')));
  ASSERT_EQ(ours["thresholds"].size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    const auto& o = ours["thresholds"][i];
    // Open3D works in float32: a sample within ~1e-6 m of a threshold may fall either side.
    EXPECT_NEAR(o["acc_percent"].get<double>(), ref[i]["acc"].get<double>(), 0.02);
    EXPECT_NEAR(o["comp_percent"].get<double>(), ref[i]["comp"].get<double>(), 0.02);
    EXPECT_NEAR(o["acc_rmse_m"].get<double>(), ref[i]["acc_rmse"].get<double>(), 2e-5);
    EXPECT_NEAR(o["comp_rmse_m"].get<double>(), ref[i]["comp_rmse"].get<double>(), 2e-5);
  }
}
