// `semesh eval mesh`: the metric definitions on hand-made distances, area-uniform
// sampling, and the whole command against an independent computation with Open3D's
// compute_point_cloud_distance on the same samples.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "analytic_map.hpp"
#include "semesh/eval/mesh_metrics.hpp"
#include "semesh/util/ply.hpp"
#include "stage_factory.hpp"
#include "test_support.hpp"

using namespace semesh;
using semesh::test::runCommand;
using semesh::test::TempDir;

TEST(MeshMetrics, FollowThePapersDefinitions) {
  // D_max = 1 drops 2.0; tau = 0.3 keeps two of the three remaining reconstruction
  // distances and one of the two ground-truth ones.
  const eval::ThresholdMetrics m = eval::metricsAt({0.01f, 0.02f, 0.5f, 2.0f}, {0.01f, 0.4f}, 1.0, 0.3);
  EXPECT_NEAR(m.acc_percent, 200.0 / 3.0, 1e-9);
  EXPECT_NEAR(m.acc_rmse, std::sqrt((0.01 * 0.01 + 0.02 * 0.02) / 2), 1e-7);
  EXPECT_NEAR(m.comp_percent, 50.0, 1e-9);
  EXPECT_NEAR(m.comp_rmse, 0.01, 1e-7);
  EXPECT_NEAR(m.f1, 2 * (200.0 / 3) * 50 / (200.0 / 3 + 50), 1e-9);
  EXPECT_EQ(m.acc_inliers, 2u);
}

TEST(MeshMetrics, SamplesAreUniformByArea) {
  SemanticMesh mesh;
  auto vertex = [&](float x, float y) {
    MeshVertex v;
    v.x = x;
    v.y = y;
    v.z = 0;
    mesh.vertices.push_back(v);
  };
  vertex(0, 0), vertex(1, 0), vertex(0, 2);       // area 1, label 1
  vertex(10, 0), vertex(13, 0), vertex(10, 2);    // area 3, label 2
  mesh.faces = {{0, 1, 2}, {3, 4, 5}};
  mesh.face_label = {1, 2};
  mesh.face_instance = {0, 0};
  const auto s = eval::sampleMeshByArea(mesh, 100000, 3);
  std::size_t second = 0;
  for (const auto& p : s) {
    second += p.label == 2;
    if (p.label == 1) {
      EXPECT_GE(p.p.x(), 0.0f);
      EXPECT_LE(p.p.x() + p.p.y() / 2, 1.0001f);  // inside the first triangle
    }
  }
  EXPECT_NEAR(second / 100000.0, 0.75, 0.01);
}

TEST(EvalMesh, AgreesWithOpen3DOnTheSameSamples) {
  TempDir dir;
  // Reconstruction: a marching-cubes sphere of radius 0.70 m (half class 1, half 2).
  SemanticMap map(0.1);
  const BlockIndexSet changed = test::fill(map, [](const Eigen::Vector3d& p) { return test::sphere(p, Eigen::Vector3d::Zero(), 0.7); },
                                           Eigen::Vector3d::Constant(-1.0), Eigen::Vector3d::Constant(1.0), 0.3);
  auto mc = test::makeStage<Mesher>(StageKind::Mesher, "marching_cubes", "{update_every: 1}");
  RunReport report;
  mc->start(report);
  mc->update(map, changed);
  writeSemanticMeshPly(dir.file("mesh.ply"), mc->mesh());
  // Ground truth: points on a sphere of radius 0.72 m, plus a far patch nothing matches.
  using T = PlyWriter::Type;
  std::vector<Eigen::Vector3f> pts;
  {
    for (int i = 0; i < 20000; ++i) {
      const double z = -1 + 2 * (i + 0.5) / 20000, phi = i * 2.399963;
      const double r = std::sqrt(1 - z * z);
      pts.emplace_back(static_cast<float>(0.72 * r * std::cos(phi)), static_cast<float>(0.72 * r * std::sin(phi)), static_cast<float>(0.72 * z));
    }
    for (int i = 0; i < 500; ++i) pts.emplace_back(3.0f + 0.01f * (i % 20), 0.01f * (i / 20), 0.0f);
    PlyWriter w(dir.file("gt.ply"));
    w.element("vertex", pts.size());
    for (const char* n : {"x", "y", "z"}) w.property(T::Float, n);
    w.property(T::UShort, "label");
    w.beginData();
    for (const auto& p : pts) {
      w.put(p.x());
      w.put(p.y());
      w.put(p.z());
      w.put(static_cast<std::uint16_t>(p.x() < 0 ? 1 : 2));
    }
    w.close();
  }
  const auto r = runCommand(std::string("'") + SEMESH_CLI + "' eval mesh --mesh " + dir.file("mesh.ply") + " --gt " + dir.file("gt.ply") +
                            " --samples 30000 --dmax 1.0 --thresholds 0.01,0.03,0.3 --json " + dir.file("m.json") + " --samples-out " +
                            dir.file("samples") + " --md " + dir.file("m.md") + " --error-ply " + dir.file("err"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("are they in one frame?"), std::string::npos) << r.output;
  {
    // The same ground truth 0.5 m away (a mesh left in the odometry's frame): warned of.
    PlyWriter w(dir.file("gt_far.ply"));
    w.element("vertex", pts.size());
    for (const char* n : {"x", "y", "z"}) w.property(T::Float, n);
    w.beginData();
    for (const auto& p : pts) {
      w.put(p.x() + 0.5f);
      w.put(p.y());
      w.put(p.z());
    }
    w.close();
    const auto far = runCommand(std::string("'") + SEMESH_CLI + "' eval mesh --mesh " + dir.file("mesh.ply") + " --gt " + dir.file("gt_far.ply") +
                                " --samples 30000 --dmax 1.0 --tau 0.05");
    ASSERT_EQ(far.exit_code, 0) << far.output;
    EXPECT_NE(far.output.find("are they in one frame? A mesh in the odometry's frame needs --align"), std::string::npos) << far.output;
  }
  const nlohmann::json ours = nlohmann::json::parse(test::readFile(dir.file("m.json")));
  // The reference: Open3D's distances on our samples, the metrics in numpy.
  const std::string script =
      "import json, sys, numpy as np, open3d as o3d\n"
      "rec = o3d.io.read_point_cloud(sys.argv[1]); gt = o3d.io.read_point_cloud(sys.argv[2])\n"
      "dr = np.asarray(rec.compute_point_cloud_distance(gt)); dg = np.asarray(gt.compute_point_cloud_distance(rec))\n"
      "out = []\n"
      "for tau in (0.01, 0.03, 0.3):\n"
      "  kr = dr[dr <= 1.0]; kg = dg[dg <= 1.0]; ir = kr[kr <= tau]; ig = kg[kg <= tau]\n"
      "  a = 100.0 * len(ir) / len(kr); c = 100.0 * len(ig) / len(kg)\n"
      "  rmse = lambda d: float(np.sqrt(np.mean(d ** 2))) if len(d) else 0.0\n"
      "  out.append({'tau': tau, 'acc_rmse': rmse(ir), 'acc': a, 'comp_rmse': rmse(ig), 'comp': c,\n"
      "              'f1': 2 * a * c / (a + c) if a + c > 0 else 0.0})\n"
      "print(json.dumps(out))\n";
  test::writeFile(dir.file("ref.py"), script);
  const std::string py = test::pythonWith("open3d");
  const auto ref_run = runCommand(py + " " + dir.file("ref.py") + " " + dir.file("samples/reconstruction.ply") + " " + dir.file("samples/ground_truth.ply"));
  ASSERT_EQ(ref_run.exit_code, 0) << ref_run.output;
  const nlohmann::json ref = nlohmann::json::parse(ref_run.output.substr(ref_run.output.rfind('[')));
  ASSERT_EQ(ours["thresholds"].size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& o = ours["thresholds"][i];
    const auto& e = ref[i];
    SCOPED_TRACE(e["tau"].get<double>());
    EXPECT_NEAR(o["acc_percent"].get<double>(), e["acc"].get<double>(), 0.01);
    EXPECT_NEAR(o["comp_percent"].get<double>(), e["comp"].get<double>(), 0.01);
    EXPECT_NEAR(o["acc_rmse_m"].get<double>(), e["acc_rmse"].get<double>(), 1e-5);
    EXPECT_NEAR(o["comp_rmse_m"].get<double>(), e["comp_rmse"].get<double>(), 1e-5);
    EXPECT_NEAR(o["f1_percent"].get<double>(), e["f1"].get<double>(), 0.01);
  }
  // The sphere is 2 cm inside the ground truth: accuracy near 2 cm; the far patch is
  // beyond D_max and does not count against completeness.
  EXPECT_NEAR(ours["at_tau"]["acc_rmse_m"].get<double>(), 0.02, 0.01);
  EXPECT_GT(ours["at_tau"]["comp_percent"].get<double>(), 99.0);
  EXPECT_TRUE(ours["per_class"].size() == 2u);
  EXPECT_GT(ours["label_accuracy_percent"].get<double>(), 95.0);
  EXPECT_TRUE(boost::filesystem::exists(dir.file("err_accuracy.ply")));
  EXPECT_NE(test::readFile(dir.file("m.md")).find("| 0.30 |"), std::string::npos);
}

namespace {

void writeLabelledPoints(const std::string& path, const std::vector<Eigen::Vector3f>& pts, const std::vector<std::uint16_t>& labels) {
  using T = PlyWriter::Type;
  PlyWriter w(path);
  w.element("vertex", pts.size());
  for (const char* n : {"x", "y", "z"}) w.property(T::Float, n);
  w.property(T::UShort, "label");
  w.beginData();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    for (int k = 0; k < 3; ++k) w.put(pts[i][k]);
    w.put(labels[i]);
  }
  w.close();
}

}  // namespace

TEST(EvalMesh, ObservedGroundTruthLimitsCompletenessNotAccuracy) {
  TempDir dir;
  // The mesh covers the half x in [0, 1] of a 2 x 1 m floor whose ground truth lies 2 cm
  // above it; the sensor hit only that half (points every 5 cm).
  SemanticMesh mesh;
  for (const auto& [x, y] : std::vector<std::pair<float, float>>{{0, 0}, {1, 0}, {1, 1}, {0, 1}}) {
    MeshVertex v;
    v.x = x;
    v.y = y;
    v.z = 0;
    mesh.vertices.push_back(v);
  }
  mesh.faces = {{0, 1, 2}, {0, 2, 3}};
  mesh.face_label = {1, 1};
  mesh.face_instance = {0, 0};
  writeSemanticMeshPly(dir.file("mesh.ply"), mesh);
  std::vector<Eigen::Vector3f> gt, hits;
  std::vector<std::uint16_t> gt_labels, hit_labels;
  // Half-centimetre offsets keep every distance to a hit off the radius itself.
  for (int i = 0; i < 200; ++i)
    for (int j = 0; j < 100; ++j) {
      gt.emplace_back(0.005f + 0.01f * i, 0.005f + 0.01f * j, 0.02f);
      gt_labels.push_back(i < 100 ? 1 : 2);
    }
  for (int i = 0; i <= 20; ++i)
    for (int j = 0; j <= 20; ++j) {
      hits.emplace_back(0.05f * i, 0.05f * j, 0.02f);
      hit_labels.push_back(1);
    }
  writeLabelledPoints(dir.file("gt.ply"), gt, gt_labels);
  writeLabelledPoints(dir.file("hits.ply"), hits, hit_labels);
  const std::string eval = std::string("'") + SEMESH_CLI + "' eval mesh --mesh " + dir.file("mesh.ply") + " --gt " + dir.file("gt.ply") +
                           " --samples 40000 --thresholds 0.03,0.05,0.1 --tau 0.1";
  const auto all = runCommand(eval + " --json " + dir.file("all.json"));
  ASSERT_EQ(all.exit_code, 0) << all.output;
  const auto seen = runCommand(eval + " --observed-gt " + dir.file("hits.ply") + " --observed-radius 0.1 --json " + dir.file("seen.json") +
                               " --samples-out " + dir.file("samples"));
  ASSERT_EQ(seen.exit_code, 0) << seen.output;
  EXPECT_NE(seen.output.find("unobserved left out"), std::string::npos) << seen.output;
  const auto a = nlohmann::json::parse(test::readFile(dir.file("all.json")));
  const auto o = nlohmann::json::parse(test::readFile(dir.file("seen.json")));
  // Observed: x < 1.1 m, 110 of the 200 columns of ground truth.
  EXPECT_EQ(o["gt_points"].get<std::size_t>(), 11000u);
  EXPECT_EQ(o["gt_points_unobserved"].get<std::size_t>(), 9000u);
  EXPECT_FALSE(a.contains("gt_points_unobserved"));
  EXPECT_NEAR(a["at_tau"]["comp_percent"].get<double>(), 54.5, 0.6);
  EXPECT_GT(o["at_tau"]["comp_percent"].get<double>(), 99.0);
  // Accuracy still measures to all of the ground truth: the same with and without.
  EXPECT_EQ(a["at_tau"]["acc_percent"].get<double>(), o["at_tau"]["acc_percent"].get<double>());
  EXPECT_EQ(a["at_tau"]["acc_rmse_m"].get<double>(), o["at_tau"]["acc_rmse_m"].get<double>());
  // The reference: the observed part chosen and completeness measured by Open3D's
  // distances on the full ground truth, the hits and our reconstruction samples.
  const std::string script =
      "import json, sys, numpy as np, open3d as o3d\n"
      "gt = o3d.io.read_point_cloud(sys.argv[1]); hits = o3d.io.read_point_cloud(sys.argv[2]); rec = o3d.io.read_point_cloud(sys.argv[3])\n"
      "near = np.asarray(gt.compute_point_cloud_distance(hits)) <= 0.1\n"
      "seen = gt.select_by_index(np.nonzero(near)[0])\n"
      "d = np.asarray(seen.compute_point_cloud_distance(rec)); d = d[d <= 1.0]\n"
      "print(json.dumps({'observed': int(near.sum()), 'comp': [100.0 * float((d <= t).mean()) for t in (0.03, 0.05, 0.1)]}))\n";
  test::writeFile(dir.file("ref.py"), script);
  const std::string py = test::pythonWith("open3d");
  const auto ref_run = runCommand(py + " " + dir.file("ref.py") + " " + dir.file("gt.ply") + " " + dir.file("hits.ply") + " " +
                                  dir.file("samples/reconstruction.ply"));
  ASSERT_EQ(ref_run.exit_code, 0) << ref_run.output;
  const auto ref = nlohmann::json::parse(ref_run.output.substr(ref_run.output.rfind('{')));
  EXPECT_EQ(o["gt_points"].get<std::size_t>(), ref["observed"].get<std::size_t>());
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_NEAR(o["thresholds"][i]["comp_percent"].get<double>(), ref["comp"][i].get<double>(), 0.01) << i;
  // A hits file with no points is an error naming it.
  writeLabelledPoints(dir.file("none.ply"), {}, {});
  const auto none = runCommand(eval + " --observed-gt " + dir.file("none.ply"));
  EXPECT_NE(none.exit_code, 0);
  EXPECT_NE(none.output.find("none.ply"), std::string::npos) << none.output;
}

TEST(EvalMesh, BadInputIsAClearError) {
  TempDir dir;
  test::writeFile(dir.file("junk.ply"), "ply\nformat ascii 1.0\nelement vertex 2\nend_header\n");
  const auto r = runCommand(std::string("'") + SEMESH_CLI + "' eval mesh --mesh " + dir.file("junk.ply") + " --gt " + dir.file("missing.ply"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("junk.ply"), std::string::npos) << r.output;
  const auto usage = runCommand(std::string("'") + SEMESH_CLI + "' eval mesh --mesh a.ply");
  EXPECT_EQ(usage.exit_code, 2) << usage.output;
}

#include "semesh/eval/uncertainty_metrics.hpp"

namespace {

/// An L of two quads meeting at a crease along z at x = y = 0 (triangle soup: unwelded),
/// classes 1 (the x wall) and 2 (the y wall).
SemanticMesh lShape() {
  SemanticMesh m;
  auto v = [&](float x, float y, float z) {
    MeshVertex p;
    p.x = x;
    p.y = y;
    p.z = z;
    m.vertices.push_back(p);
    return static_cast<std::uint32_t>(m.vertices.size() - 1);
  };
  auto quad = [&](Eigen::Vector3f a, Eigen::Vector3f b, Eigen::Vector3f c, Eigen::Vector3f d, std::uint16_t label) {
    m.faces.push_back({v(a.x(), a.y(), a.z()), v(b.x(), b.y(), b.z()), v(c.x(), c.y(), c.z())});
    m.faces.push_back({v(a.x(), a.y(), a.z()), v(c.x(), c.y(), c.z()), v(d.x(), d.y(), d.z())});
    m.face_label.insert(m.face_label.end(), {label, label});
    m.face_instance.insert(m.face_instance.end(), {0u, 0u});
  };
  quad({0, 0, 0}, {2, 0, 0}, {2, 0, 1}, {0, 0, 1}, 1);
  quad({0, 0, 0}, {0, 2, 0}, {0, 2, 1}, {0, 0, 1}, 2);
  return m;
}

}  // namespace

TEST(EvalUncertainty, FindsCreasesAndClassEdgesAndMeasuresTheLift) {
  const SemanticMesh gt = lShape();
  const eval::FeatureEdges e = eval::featureEdges(gt, 30, 0.01);
  EXPECT_EQ(e.creases, 1u);      // the shared edge at x = y = 0
  EXPECT_EQ(e.class_edges, 1u);  // the same edge separates the classes
  EXPECT_EQ(e.open_edges, 6u);   // the L's outline
  // A "reconstruction": 100 vertices along the x wall, far from the outline (z = 0.5),
  // the 10 nearest the crease flagged geometric.
  SemanticMesh rec;
  for (int i = 0; i < 100; ++i) {
    MeshVertex p;
    p.x = 0.005f + 0.019f * i;
    p.y = 0.0f;
    p.z = 0.5f;
    p.s_geom = i < 10 ? 0.9f : 0.0f;
    p.s_sem = 0.0f;
    rec.vertices.push_back(p);
  }
  eval::UncertaintyEvalOptions o;
  o.radius = 0.2;
  o.top_share = 0.1;
  const auto rows = eval::evaluateFlagLocations(rec, gt, o);
  ASSERT_EQ(rows.size(), 4u);
  // Within 0.2 m of the crease or the outline: x <= 0.2 (i <= 10: 11 of 100) and x >= 1.8
  // (i >= 95: 5; the last vertex is at x = 1.886).
  EXPECT_NEAR(rows[0].share_all_near, 0.16, 1e-9);
  EXPECT_EQ(rows[0].selected, 10u);
  EXPECT_DOUBLE_EQ(rows[0].share_selected_near, 1.0);
  EXPECT_NEAR(rows[0].lift, 1.0 / 0.16, 1e-9);
}
