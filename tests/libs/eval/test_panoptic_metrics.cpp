// Panoptic quality on hand-built cases whose PQ is known, and against an independent
// computation (panoptic_reference.py, numpy) through `semesh eval panoptic`.
#include <cmath>
#include <fstream>
#include <algorithm>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "semesh/eval/panoptic_metrics.hpp"
#include "semesh/util/ply.hpp"
#include "test_support.hpp"

using namespace semesh;
using eval::PanopticSample;

namespace {

// ADE20K ids: wall and floor are stuff, column (42) and bench (69) things.
constexpr std::uint16_t kWall = 0, kFloor = 3, kColumn = 42, kBench = 69;

/// n samples of ground truth (class, instance) predicted as (class, instance).
void add(std::vector<PanopticSample>& s, int n, std::uint16_t gc, std::uint32_t gi, std::uint16_t pc, std::uint32_t pi) {
  for (int k = 0; k < n; ++k) s.push_back(PanopticSample{gc, pc, gi, pi});
}

const eval::PanopticClassResult& row(const eval::PanopticResult& r, std::uint16_t id) {
  for (const auto& c : r.classes)
    if (c.id == id) return c;
  throw std::runtime_error("no row for class " + std::to_string(id));
}

eval::PanopticResult evaluate(const std::vector<PanopticSample>& s) { return eval::evaluatePanoptic(s, ClassTable::ade20k()); }

/// A w x w square at height z with its corner at (x0, y0), two faces of one class and instance.
void addSquare(SemanticMesh& m, float x0, float y0, float w, float z, std::uint16_t label, std::uint32_t instance) {
  const auto base = static_cast<std::uint32_t>(m.vertices.size());
  for (float y : {y0, y0 + w})
    for (float x : {x0, x0 + w}) {
      MeshVertex v;
      v.x = x;
      v.y = y;
      v.z = z;
      m.vertices.push_back(v);
    }
  m.faces.push_back({base, base + 1, base + 3});
  m.faces.push_back({base, base + 3, base + 2});
  for (int k = 0; k < 2; ++k) {
    m.face_label.push_back(label);
    m.face_instance.push_back(instance);
  }
}

}  // namespace

TEST(PanopticQuality, APerfectSegmentationScoresOne) {
  std::vector<PanopticSample> s;
  add(s, 500, kWall, 7, kWall, 99);  // stuff: instance ids do not matter
  add(s, 100, kColumn, 1, kColumn, 11);
  add(s, 100, kColumn, 2, kColumn, 12);
  const auto r = evaluate(s);
  EXPECT_DOUBLE_EQ(r.pq, 1.0);
  EXPECT_DOUBLE_EQ(r.pq_thing, 1.0);
  EXPECT_DOUBLE_EQ(r.pq_stuff, 1.0);
  EXPECT_EQ(row(r, kColumn).tp, 2);
  EXPECT_EQ(r.objects, 2);
  EXPECT_DOUBLE_EQ(r.objects_whole, 1.0);
  EXPECT_DOUBLE_EQ(r.instances_per_object, 1.0);
}

TEST(PanopticQuality, TwoObjectsMergedIntoOneMatchNeither) {
  // One predicted bench over two real ones of equal size: IoU 1/2 with each, not > 1/2.
  std::vector<PanopticSample> s;
  add(s, 100, kBench, 1, kBench, 5);
  add(s, 100, kBench, 2, kBench, 5);
  const auto r = evaluate(s);
  const auto& b = row(r, kBench);
  EXPECT_EQ(b.tp, 0);
  EXPECT_EQ(b.fp, 1);
  EXPECT_EQ(b.fn, 2);
  EXPECT_DOUBLE_EQ(b.pq, 0.0);
}

TEST(PanopticQuality, OneObjectSplitInThree) {
  // 60 / 15 / 15 of a 90-sample column: the largest part matches at IoU 2/3, the other
  // two are false positives: PQ = (2/3) / (1 + 2/2) = 1/3, SQ 2/3, RQ 1/2.
  std::vector<PanopticSample> s;
  add(s, 60, kColumn, 1, kColumn, 11);
  add(s, 15, kColumn, 1, kColumn, 12);
  add(s, 15, kColumn, 1, kColumn, 13);
  const auto r = evaluate(s);
  const auto& c = row(r, kColumn);
  EXPECT_EQ(c.tp, 1);
  EXPECT_EQ(c.fp, 2);
  EXPECT_EQ(c.fn, 0);
  EXPECT_NEAR(c.sq, 2.0 / 3, 1e-12);
  EXPECT_NEAR(c.rq, 0.5, 1e-12);
  EXPECT_NEAR(c.pq, 1.0 / 3, 1e-12);
  EXPECT_DOUBLE_EQ(r.objects_whole, 0.0);  // 60 of 90 < 80 %
  EXPECT_DOUBLE_EQ(r.instances_per_object, 3.0);
  // In three equal parts nothing matches.
  std::vector<PanopticSample> thirds;
  for (std::uint32_t part = 0; part < 3; ++part) add(thirds, 30, kColumn, 1, kColumn, 20 + part);
  const auto t = evaluate(thirds);
  EXPECT_EQ(row(t, kColumn).fp, 3);
  EXPECT_EQ(row(t, kColumn).fn, 1);
}

TEST(PanopticQuality, AMissedObjectIsAFalseNegativeAndWidensTheClassThatTookIt) {
  // A column of 100 samples labelled as wall: column FN 1; the wall's predicted segment
  // holds its 900 samples and the column's: IoU 900 / 1000.
  std::vector<PanopticSample> s;
  add(s, 900, kWall, 0, kWall, 0);
  add(s, 100, kColumn, 3, kWall, 0);
  const auto r = evaluate(s);
  const auto& c = row(r, kColumn);
  EXPECT_EQ(c.fn, 1);
  EXPECT_EQ(c.tp + c.fp, 0);
  EXPECT_NEAR(row(r, kWall).pq, 0.9, 1e-12);
  EXPECT_EQ(r.objects, 1);
  EXPECT_DOUBLE_EQ(r.objects_whole, 0.0);
}

TEST(PanopticQuality, VoidIsLeftOut) {
  std::vector<PanopticSample> s;
  add(s, 100, kFloor, 0, kFloor, 0);
  // 50 samples of the predicted floor lie where the ground truth has no class: not part of
  // the union, so the floor still scores 1.
  add(s, 50, kNoLabel, 0, kFloor, 0);
  // A predicted bench entirely over void is no false positive.
  add(s, 40, kNoLabel, 0, kBench, 9);
  // Unlabelled faces over a real bench: no evidence, left out (the bench is not missed).
  add(s, 30, kBench, 4, kNoLabel, 0);
  const auto r = evaluate(s);
  EXPECT_DOUBLE_EQ(row(r, kFloor).pq, 1.0);
  EXPECT_EQ(r.classes.size(), 1u);  // no bench row: neither FP nor FN
  EXPECT_EQ(r.pred_void, 30u);
  EXPECT_EQ(r.gt_void, 90u);
  // Ground truth counted as not reconstructed does widen its segment: 100 / 125.
  std::vector<PanopticSample> t;
  add(t, 100, kFloor, 0, kFloor, 0);
  for (int k = 0; k < 25; ++k) t.push_back(PanopticSample{kFloor, kNoLabel, 0, 0, false});
  EXPECT_NEAR(row(evaluate(t), kFloor).pq, 0.8, 1e-12);
}

TEST(PanopticQuality, MeshSamplesTakeTheirNearestGroundTruth) {
  // Two unit squares side by side (x in [0, 1] and [1, 2]), as a mesh and as ground truth;
  // the mesh is shifted by 3 m and brought back by the alignment.
  SemanticMesh gt_mesh, mesh;
  addSquare(gt_mesh, 0, 0, 1, 0, kBench, 1);
  addSquare(gt_mesh, 1, 0, 1, 0, kBench, 2);
  addSquare(mesh, 3, 0, 1, 0, kBench, 8);
  addSquare(mesh, 4, 0, 1, 0, kColumn, 9);
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T(0, 3) = -3;
  const auto rec = eval::sampleFaces(mesh, 2000, 1), gt = eval::sampleFaces(gt_mesh, 2000, 2);
  EXPECT_NEAR(rec.area, 2.0, 1e-9);
  EXPECT_EQ(rec.points.size(), 4000u);
  const auto samples = eval::panopticSamples(rec, gt, T, 0.05);
  std::size_t right = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) right += samples[i].gt_instance == (samples[i].pred_instance == 8 ? 1u : 2u);
  EXPECT_GT(right, samples.size() * 98 / 100);  // all but along the shared edge
  const auto r = eval::evaluatePanoptic(samples, ClassTable::ade20k());
  EXPECT_EQ(row(r, kBench).tp, 1);
  EXPECT_EQ(row(r, kBench).fn, 1);
  EXPECT_EQ(row(r, kColumn).fp, 1);
  // Without the alignment nothing is near: everything void.
  EXPECT_EQ(eval::evaluatePanoptic(eval::panopticSamples(rec, gt, Eigen::Matrix4d::Identity(), 0.05), ClassTable::ade20k()).gt_void, 4000u);
}

TEST(PanopticQuality, TheCommandAgreesWithAnIndependentComputation) {
  // A floor and twelve benches, the prediction with merges, splits, a missed bench, a
  // wrong class and unlabelled faces; semesh eval panoptic's JSON against numpy's PQ on
  // the samples it wrote.
  test::TempDir d;
  SemanticMesh gt, pred;
  for (int i = 0; i < 12; ++i) {
    const float x = 2.0f * static_cast<float>(i % 4), y = 2.0f * static_cast<float>(i / 4);
    addSquare(gt, x, y, 1, 0.5f, kBench, static_cast<std::uint32_t>(100 + i));
    // Predictions, a quarter of a bench at a time: bench 3 split in four instances, 4, 5
    // and 8 merged into one, 6 labelled column, 7 unlabelled, the rest one instance each.
    for (int q = 0; q < 4; ++q) {
      std::uint32_t inst = static_cast<std::uint32_t>(500 + i);
      std::uint16_t cls = kBench;
      if (i == 3) inst = 600 + static_cast<std::uint32_t>(q);
      if (i == 5 || i == 8) inst = 504;
      if (i == 6) cls = kColumn;
      if (i == 7) cls = kNoLabel;
      addSquare(pred, x + 0.5f * static_cast<float>(q / 2), y + 0.5f * static_cast<float>(q % 2), 0.5f, 0.5f, cls, inst);
    }
  }
  addSquare(gt, -1, -1, 9, 0, kFloor, 0);
  addSquare(pred, -1, -1, 9, 0, kFloor, 0);
  writeSemanticMeshPly(d.file("gt.ply"), gt);
  writeSemanticMeshPly(d.file("pred.ply"), pred);
  const auto run = test::runCommand(std::string("'") + SEMESH_CLI + "' eval panoptic --mesh " + d.file("pred.ply") + " --gt " + d.file("gt.ply") +
                                    " --density 900 --max-dist 0.05 --json " + d.file("r.json") + " --samples-out " + d.file("s.csv"));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const std::string py = test::pythonWith("numpy");
  const auto ref = test::runCommand(py + " " + SEMESH_SOURCE_DIR + "/tests/libs/eval/panoptic_reference.py " + d.file("s.csv") + " " +
                                    std::to_string(kBench) + "," + std::to_string(kColumn) + " " + d.file("ref.json"));
  ASSERT_EQ(ref.exit_code, 0) << ref.output;
  const auto ours = nlohmann::json::parse(test::readFile(d.file("r.json")));
  const auto theirs = nlohmann::json::parse(test::readFile(d.file("ref.json")));
  for (const char* k : {"pq", "sq", "rq"}) {
    EXPECT_NEAR(ours[k].get<double>(), theirs[k].get<double>(), 1e-12) << k;
    EXPECT_NEAR(ours["thing"][k].get<double>(), theirs["thing"][k].get<double>(), 1e-12) << k;
    EXPECT_NEAR(ours["stuff"][k].get<double>(), theirs["stuff"][k].get<double>(), 1e-12) << k;
  }
  for (const auto& c : ours["classes"]) {
    const std::string id = std::to_string(c["id"].get<int>());
    ASSERT_TRUE(theirs["classes"].contains(id)) << id;
    for (const char* k : {"tp", "fp", "fn"}) EXPECT_EQ(c[k].get<int>(), theirs["classes"][id][k].get<int>()) << id << " " << k;
    EXPECT_NEAR(c["pq"].get<double>(), theirs["classes"][id]["pq"].get<double>(), 1e-12) << id;
  }
  // What the construction makes, of twelve benches: six matched; bench 3 in quarters and
  // 4 + 5 + 8 merged match nothing (4 misses, 5 false positives); bench 6, predicted a
  // column, is a miss and the column's false positive; bench 7, unlabelled, is not
  // counted at all.
  const auto bench = std::find_if(ours["classes"].begin(), ours["classes"].end(), [](const auto& c) { return c["id"] == kBench; });
  ASSERT_NE(bench, ours["classes"].end());
  EXPECT_EQ((*bench)["tp"].get<int>(), 6);
  EXPECT_EQ((*bench)["fn"].get<int>(), 5);
  EXPECT_EQ((*bench)["fp"].get<int>(), 5);
  EXPECT_EQ(ours["objects"].get<int>(), 11);
}
