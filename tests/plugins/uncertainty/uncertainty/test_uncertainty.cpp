// Uncertainty evidence on hand-made neighbourhoods with known answers, and the stage on a
// map with a crease and a class boundary.
#include <gtest/gtest.h>

#include <random>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "semesh/host/uncertainty_feed.hpp"
#include "uncertainty_testing.hpp"
#include "stage_factory.hpp"

using namespace semesh;
using namespace semesh::unc;

TEST(UncertaintyEvidence, HistogramDispersionAndNeighbourDisagreement) {
  SemanticVoxel v;
  EXPECT_DOUBLE_EQ(labelDispersion(v), 0.0);  // no evidence: consensus 1
  v.hist_label = {{7, 9, kNoLabel, kNoLabel}};
  v.hist_count = {{3 * 1024, 1 * 1024, 0, 0}};
  EXPECT_NEAR(labelDispersion(v), 0.25, 1e-9);  // {a: 3, b: 1}
  EXPECT_DOUBLE_EQ(neighbourDisagreement(7, {{7, 7, kNoLabel, 7, 7, 7}}), 0.0);
  EXPECT_DOUBLE_EQ(neighbourDisagreement(7, {{7, 7, 9, 7, 7, 7}}), 1.0);
  EXPECT_DOUBLE_EQ(neighbourDisagreement(kNoLabel, {{9, 9, 9, 9, 9, 9}}), 0.0);
}

TEST(UncertaintyEvidence, CurvatureOfPlanesLinesAndBlobs) {
  auto ratio = [](const std::vector<Eigen::Vector3d>& pts) {
    double n = 0;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
    for (const auto& p : pts) {
      n += 1;
      sum += p;
      outer += p * p.transpose();
    }
    return curvatureRatio(n, sum, outer);
  };
  std::vector<Eigen::Vector3d> plane, blob, corner;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) {
      plane.emplace_back(0.01 * i, 0.01 * j, 0.3);
      corner.emplace_back(0.01 * i, 0.01 * j, 0.0);
      corner.emplace_back(0.0, 0.01 * i, 0.01 * j);
    }
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k) blob.emplace_back(i, j, k);
  EXPECT_NEAR(ratio(plane), 0.0, 1e-9);
  EXPECT_NEAR(ratio(blob), 1.0 / 3.0, 5e-6);  // isotropic: the maximum (a triple root, found to ~cbrt(eps))
  EXPECT_GT(ratio(corner), 0.1);
  // Statistics kept relative to another centre give the same covariance.
  PointStats s;
  for (const auto& p : plane) s.add((p - Eigen::Vector3d(0.05, 0.05, 0.25)).cast<float>());
  double n = 0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  accumulateShifted(s, Eigen::Vector3d(1.0, -2.0, 0.5), n, sum, outer);
  EXPECT_NEAR(curvatureRatio(n, sum, outer), 0.0, 1e-6);
}

TEST(UncertaintyEvidence, CurvatureMatchesEigensWhateverTheShape) {
  // Points spread by (sx, sy, sz) in a rotated frame, from flat to isotropic, against
  // Eigen's symmetric eigen-solver on the same covariance.
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  const std::array<Eigen::Vector3d, 6> spreads = {Eigen::Vector3d(0.05, 0.05, 0.0), Eigen::Vector3d(0.05, 0.05, 0.002),
                                                  Eigen::Vector3d(0.05, 0.001, 0.001), Eigen::Vector3d(0.05, 0.03, 0.01),
                                                  Eigen::Vector3d(0.04, 0.04, 0.04), Eigen::Vector3d(1e-4, 1e-4, 1e-4)};
  double worst = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const Eigen::Vector3d& spread = spreads[static_cast<std::size_t>(trial) % spreads.size()];
    const Eigen::Matrix3d R = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
    const Eigen::Vector3d offset(0.03 * normal(rng), 0.03 * normal(rng), 0.03 * normal(rng));
    double n = 0;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
    for (int i = 0; i < 3 + trial % 40; ++i) {
      const Eigen::Vector3d q = R * spread.cwiseProduct(Eigen::Vector3d(normal(rng), normal(rng), normal(rng))) + offset;
      n += 1;
      sum += q;
      outer += q * q.transpose();
    }
    const Eigen::Vector3d mean = sum / n;
    const Eigen::Matrix3d C = outer / n - mean * mean.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(C, Eigen::EigenvaluesOnly);
    const double expected = std::clamp(solver.eigenvalues()(0) / C.trace(), 0.0, 1.0);
    worst = std::max(worst, std::abs(curvatureRatio(n, sum, outer) - expected));
  }
  EXPECT_LT(worst, 5e-6);  // scores are kept to 1/65535 of e_curv = 3 x this ratio
  // Exactly isotropic (a triple root) and exactly collinear points.
  auto ratioOf = [](const std::vector<Eigen::Vector3d>& pts) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
    for (const auto& p : pts) {
      sum += p;
      outer += p * p.transpose();
    }
    return curvatureRatio(static_cast<double>(pts.size()), sum, outer);
  };
  EXPECT_NEAR(ratioOf({{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}}), 1.0 / 3.0, 5e-6);
  EXPECT_NEAR(ratioOf({{0, 0, 0}, {0.1, 0.2, 0.3}, {0.2, 0.4, 0.6}}), 0.0, 1e-9);
}

TEST(UncertaintyEvidence, FastAcosAndAxisShiftedSumsMatchTheirReferences) {
  double worst = 0;
  for (int k = 0; k <= 100000; ++k) {
    const double x = k / 100000.0;
    worst = std::max(worst, std::abs(acosUnit(x) - std::acos(x)));
  }
  EXPECT_LT(worst, 5e-8);  // scores are kept to 1/65535
  EXPECT_EQ(acosUnit(1.0), 0.0);
  EXPECT_DOUBLE_EQ(acosUnit(0.0), M_PI / 2);
  // A voxel's 6-neighbours' statistics shifted along their axis, against the general
  // 3x3 shift, on arbitrary points.
  PointStats s;
  for (int i = 0; i < 17; ++i) s.add(Eigen::Vector3f(0.03f * std::sin(i * 1.7f), 0.04f * std::cos(i * 0.9f), 0.01f * i - 0.08f));
  for (int axis = 0; axis < 3; ++axis)
    for (double d : {0.1, -0.1}) {
      NeighbourhoodSums fast;
      fast.add(s);
      fast.addShifted(s, axis, d);
      double n = 0;
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
      accumulateShifted(s, Eigen::Vector3d::Zero(), n, sum, outer);
      accumulateShifted(s, Eigen::Vector3d::Unit(axis) * d, n, sum, outer);
      EXPECT_DOUBLE_EQ(fast.n, n);
      EXPECT_LT((fast.sumVector() - sum).norm(), 1e-6) << axis << " " << d;
      EXPECT_LT((fast.outerMatrix() - outer).norm(), 1e-6) << axis << " " << d;
    }
}

TEST(UncertaintyEvidence, NormalChangeGradientGatingAndEma) {
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(normalChange(z, std::vector<Eigen::Vector3d>{z, -z, z}), 0.0, 1e-9);  // unoriented
  EXPECT_NEAR(normalChange(z, std::vector<Eigen::Vector3d>{Eigen::Vector3d::UnitX(), z}), 0.5, 1e-9);
  EXPECT_DOUBLE_EQ(gradientExcess(1.0, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(gradientExcess(1.25, 0.5), 0.5);
  EXPECT_DOUBLE_EQ(gradientExcess(3.0, 0.5), 1.0);
  const double b = 0.3;
  EXPECT_DOUBLE_EQ(bandGate(0.0, b, 0.1, true), 1.0);
  EXPECT_DOUBLE_EQ(bandGate(b / 2, b, 0.1, true), 0.5);
  EXPECT_DOUBLE_EQ(bandGate(b, b, 0.1, true), 0.1);
  EXPECT_DOUBLE_EQ(bandGate(2 * b, b, 0.1, true), 0.1);
  EXPECT_DOUBLE_EQ(bandGate(b, b, 0.1, false), 1.0);
  EXPECT_DOUBLE_EQ(bandGate(1.01 * b, b, 0.1, false), 0.0);
  double s = 0;
  for (int i = 0; i < 200; ++i) s = ema(s, 0.7, 0.2);
  EXPECT_NEAR(s, 0.7, 1e-9);
  // e_grad only counts where curvature or normal change say the geometry is interesting.
  Weights w;
  EXPECT_DOUBLE_EQ(geometricEvidence(1.0, 0.0, 0.0, w), 0.0);
  EXPECT_NEAR(geometricEvidence(1.0, 0.3, 0.6, w), (0.6 + 0.3 + 0.6) / 3, 1e-12);
  EXPECT_EQ(categoryOf(0.6, 0.1, 0.5, 0.5), Category::SemanticOnly);
  EXPECT_EQ(categoryOf(0.6, 0.6, 0.5, 0.5), Category::Both);
}

namespace {

/// A map whose field is the distance to an L-shaped wall (planes x = 0 and y = 0 meeting
/// at a right-angle crease along z), classes 1 (x < 0.5) and 2, and points on the wall.
struct CornerScene {
  SemanticMap map{0.05};
  LabelledCloud points;
  CornerScene() {
    for (int bz = 0; bz < 2; ++bz)
      for (int by = -1; by < 3; ++by)
        for (int bx = -1; bx < 3; ++bx) {
          SemanticMap::Block& b = map.allocate(BlockIndex(bx, by, bz));
          for (int i = 0; i < 512; ++i) {
            const Eigen::Vector3d c = map.voxelCenter(b.index * 8 + Eigen::Vector3i(i & 7, (i >> 3) & 7, i >> 6));
            // Free space is the quadrant x > 0, y > 0; the walls x = 0 and y = 0 bound it.
            const double d = c.x() >= 0 && c.y() >= 0 ? std::min(c.x(), c.y())
                                                      : -std::hypot(std::max(-c.x(), 0.0), std::max(-c.y(), 0.0));
            SemanticVoxel& v = b.voxels[static_cast<std::size_t>(i)];
            v.sdf = static_cast<float>(std::clamp(d, -0.15, 0.15));
            v.weight = 10;
            v.label = c.x() < 0.5 ? 1 : 2;
            v.hist_label = {{v.label, kNoLabel, kNoLabel, kNoLabel}};
            v.hist_count = {{1024, 0, 0, 0}};
          }
        }
    for (int i = 0; i < 60; ++i)
      for (int k = 0; k < 16; ++k) {
        LabelledPoint p;
        p.x = static_cast<float>(0.013 * i + 0.001);
        p.y = 0.0005f;
        p.z = static_cast<float>(0.013 * k + 0.02);
        points.push_back(p);
        p.x = 0.0005f;
        p.y = static_cast<float>(0.013 * i + 0.001);
        points.push_back(p);
      }
  }
};

/// The corner's points as a sensor 1 m off sees them (frame L, axes the world's), labelled
/// with the map's classes, for the tests that integrate them with semantic_tsdf first.
struct CornerFromASensor {
  Eigen::Isometry3d T_W_L = Eigen::Isometry3d::Identity();
  LabelledCloud points_L;
  explicit CornerFromASensor(const CornerScene& scene) : points_L(scene.points) {
    T_W_L.translation() = Eigen::Vector3d(1.0, 0.9, 0.1);
    for (auto& p : points_L.points) {
      p.label = p.x < 0.5f ? 1 : 2;
      p.confidence = 0.9f;
      p.getVector3fMap() = (T_W_L.inverse() * p.getVector3fMap().cast<double>()).cast<float>();
    }
  }
};

/// `scans` times: the corner integrated into `map`, handed to the stage, scored when due.
void integrateAndScore(Integrator& tsdf, Uncertainty& stage, const UncertaintyFeed& feed, const CornerFromASensor& seen, SemanticMap& map,
                       int scans) {
  for (int k = 0; k < scans; ++k) {
    BlockIndexSet changed;
    tsdf.integrate(seen.points_L, seen.T_W_L, map, changed);
    feed(seen.points_L, seen.T_W_L);
    stage.update(map, changed);
  }
}

/// One update() with nothing changed by an integrator (the blocks it rescored are not needed here).
void updateScores(Uncertainty& stage, SemanticMap& map) {
  BlockIndexSet rescored;
  stage.update(map, rescored);
}

}  // namespace

TEST(UncertaintyStage, FlagsTheCreaseAndTheClassBoundaryNotTheFlatWall) {
  CornerScene scene;
  auto stage = test::makeStage<Uncertainty>(StageKind::Uncertainty, "uncertainty", "{update_every: 1}");
  RunReport report;
  stage->start(report);
  for (int k = 0; k < 30; ++k) {
    stage->observe(scene.points, Eigen::Isometry3d::Identity());
    updateScores(*stage, scene.map);
  }
  EXPECT_GT(report.counter("uncertainty.voxel_updates"), 0);
  auto at = [&](double x, double y, double z) { return scene.map.voxel(scene.map.voxelIndexOf(Eigen::Vector3d(x, y, z))); };
  const SemanticVoxel* crease = at(0.01, 0.01, 0.1);
  const SemanticVoxel* flat = at(0.3, 0.01, 0.1);
  const SemanticVoxel* boundary = at(0.49, 0.01, 0.1);
  ASSERT_TRUE(crease && flat && boundary);
  EXPECT_GT(crease->geometricScore(), 3 * flat->geometricScore()) << crease->geometricScore() << " vs " << flat->geometricScore();
  EXPECT_GT(crease->geometricScore(), 0.1);
  std::printf("s_geom crease %.3f flat %.3f; s_sem boundary %.3f flat %.3f\n", crease->geometricScore(), flat->geometricScore(),
              boundary->semanticScore(), flat->semanticScore());
  EXPECT_LT(flat->semanticScore(), 0.05);
  EXPECT_GT(boundary->semanticScore(), 0.45);  // e_neigh = 1, e_conc = 0: e_sem = 0.5
  stage->finish();
}

TEST(UncertaintyStage, ScoringEveryFewScansSettlesWhereScoringEveryScanDoes) {
  // A static scene seen the same way 30 times: the evidence does not change, so one EMA
  // step per scan that hit a voxel, taken every 5 (or 7: 30 is no multiple) scans, must
  // land where 30 single steps do.
  auto run = [](int every, int max_waiting = 1 << 21) {
    CornerScene scene;
    auto stage = test::makeStage<Uncertainty>(
        StageKind::Uncertainty, "uncertainty",
        "{update_every: " + std::to_string(every) + ", max_waiting_points: " + std::to_string(max_waiting) + "}");
    RunReport report;
    stage->start(report);
    for (int k = 0; k < 30; ++k) {
      stage->observe(scene.points, Eigen::Isometry3d::Identity());
      updateScores(*stage, scene.map);
    }
    stage->finish();  // scores the scans since the last scoring
    std::vector<std::pair<double, double>> scores;
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.01, 0.01, 0.1), Eigen::Vector3d(0.3, 0.01, 0.1), Eigen::Vector3d(0.49, 0.01, 0.1),
                                     Eigen::Vector3d(0.01, 0.4, 0.2)}) {
      const SemanticVoxel* v = scene.map.voxel(scene.map.voxelIndexOf(p));
      scores.emplace_back(v->semanticScore(), v->geometricScore());
    }
    return scores;
  };
  const auto every_scan = run(1);
  EXPECT_GT(every_scan[0].second, 0.1);  // the crease has a geometric score to compare
  EXPECT_GT(every_scan[2].first, 0.45);  // the class boundary a semantic one
  // Points wait for the scoring to be folded, or are folded early when too many wait
  // (here after every second scan): the same statistics, so exactly the same scores.
  EXPECT_EQ(run(10), run(10, 3000));
  for (int every : {5, 7}) {
    const auto sparse = run(every);
    for (std::size_t k = 0; k < every_scan.size(); ++k) {
      EXPECT_NEAR(sparse[k].first, every_scan[k].first, 1e-3) << "update_every " << every << ", voxel " << k;
      EXPECT_NEAR(sparse[k].second, every_scan[k].second, 1e-3) << "update_every " << every << ", voxel " << k;
    }
  }
}

TEST(UncertaintyStage, PointsWithoutAReturnOrFarAwayAreLeftOutAndCounted) {
  CornerScene scene;
  LabelledCloud points = scene.points;
  LabelledPoint bad;
  bad.x = NAN;  // no return
  points.push_back(bad);
  bad.x = bad.y = bad.z = 0;  // at the sensor: no return either
  points.push_back(bad);
  bad.x = 3e5f;  // would overflow voxel indices
  points.push_back(bad);
  auto stage = test::makeStage<Uncertainty>(StageKind::Uncertainty, "uncertainty", "{update_every: 1}");
  RunReport report;
  stage->start(report);
  stage->observe(points, Eigen::Isometry3d::Identity());
  updateScores(*stage, scene.map);
  stage->finish();
  EXPECT_EQ(report.counter("uncertainty.points_too_far"), 1);
  EXPECT_GT(report.counter("uncertainty.voxel_updates"), 0);
}

TEST(UncertaintyStage, PointsGroupedByTheIntegratorGiveTheScoresOfPointsGroupedHere) {
  // The corner's points seen from a sensor 1 m off, integrated by semantic_tsdf. Once
  // the uncertainty stage takes the integrator's grouped points (UncertaintyFeed, as the
  // pipeline connects them), once it groups the points itself: the same voxels scored,
  // with the same scores up to the rounding of the points' offsets (float in the world
  // frame here, double in the integrator).
  const CornerFromASensor seen{CornerScene()};
  struct Run {
    SemanticMap map{0.05};
    std::int64_t voxel_updates = 0;
    bool grouped = false;
  };
  auto run = [&](bool grouped) {
    Run out;
    auto tsdf = test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", "{voxel_size: 0.05}");
    // Every hit voxel scored (not only those an output reads), so that all are compared.
    auto stage = test::makeStage<Uncertainty>(
        StageKind::Uncertainty, "uncertainty",
        std::string("{update_every: 4, score_read_voxels_only: false, grouped_points: ") + (grouped ? "true" : "false") + "}");
    const UncertaintyFeed feed(tsdf.get(), stage.get());
    out.grouped = feed.grouped();
    RunReport report;
    tsdf->start(report);
    stage->start(report);
    integrateAndScore(*tsdf, *stage, feed, seen, out.map, 10);
    stage->finish();
    out.voxel_updates = report.counter("uncertainty.voxel_updates");
    return out;
  };
  const Run here = run(false), handed = run(true);
  EXPECT_FALSE(here.grouped);
  EXPECT_TRUE(handed.grouped);
  EXPECT_GT(here.voxel_updates, 100);
  EXPECT_EQ(here.voxel_updates, handed.voxel_updates);
  int compared = 0, scored = 0, worst = 0;
  float top_geom = 0, top_sem = 0;
  here.map.forEachBlock([&](const SemanticMap::Block& b) {
    const SemanticMap::Block* other = handed.map.find(b.index);
    ASSERT_NE(other, nullptr);
    for (int i = 0; i < SemanticMap::Block::kVoxels; ++i) {
      const SemanticVoxel &u = b.voxels[static_cast<std::size_t>(i)], &v = other->voxels[static_cast<std::size_t>(i)];
      ASSERT_EQ(u.sdf, v.sdf);  // the same integration
      worst = std::max({worst, std::abs(int(u.s_sem) - int(v.s_sem)), std::abs(int(u.s_geom) - int(v.s_geom))});
      scored += u.s_geom > 0 || u.s_sem > 0;
      top_geom = std::max(top_geom, u.geometricScore());
      top_sem = std::max(top_sem, u.semanticScore());
      ++compared;
    }
  });
  std::printf("%d voxels with scores, highest s_geom %.3f, s_sem %.3f; largest difference %d / 65535\n", scored, top_geom, top_sem, worst);
  EXPECT_GT(scored, 100);
  EXPECT_GT(top_geom, 0.1);  // the crease: scores worth comparing
  EXPECT_GT(top_sem, 0.1);   // the class boundary
  EXPECT_LE(worst, 2) << "score units of 1/65535, over " << compared << " voxels";
}

TEST(UncertaintyStage, RefusesGroupedPointsThatDoNotHoldTogether) {
  // What another integrator plugin hands on is checked before it is read: a clear error,
  // not an out-of-bounds read.
  auto uncertainty = test::makeStage<Uncertainty>(StageKind::Uncertainty, "uncertainty", "{update_every: 1}");
  RunReport report;
  uncertainty->start(report);
  auto* stage = dynamic_cast<GroupedPointsSink*>(uncertainty.get());
  ASSERT_NE(stage, nullptr);
  GroupedScanPoints good;
  good.blocks = {BlockIndex(0, 0, 0), BlockIndex(1, 0, 0)};
  good.starts = {0, 2, 3};
  good.points = {{Eigen::Vector3f(0.01f, 0, 0), 9}, {Eigen::Vector3f(0, 0.01f, 0), 10}, {Eigen::Vector3f(0, 0, 0.01f), 0}};
  EXPECT_NO_THROW(stage->observeGrouped(good));
  auto refused = [&](GroupedScanPoints bad, const std::string& why) {
    try {
      stage->observeGrouped(bad);
      ADD_FAILURE() << "accepted: " << why;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("integrator"), std::string::npos) << e.what();
    }
  };
  GroupedScanPoints bad = good;
  bad.starts = {0, 3};
  refused(bad, "one more expected");
  bad = good;
  bad.starts = {0, 2, 5};
  refused(bad, "from 0 to the number of points");
  bad = good;
  bad.starts = {0, 4, 3};
  refused(bad, "decrease at group 1");
  bad = good;
  bad.points[1].local = 512;
  refused(bad, "voxel index 512");
  bad = good;
  bad.points[2].offset.x() = NAN;
  refused(bad, "not finite");
}

TEST(UncertaintyStage, AddsTheBlocksItRescoredToTheChangedSet) {
  // The mesher learns about changed scores only through the changed set: update() adds
  // the blocks it scored, and nothing on the scans it only collects points.
  CornerScene scene;
  auto stage = test::makeStage<Uncertainty>(StageKind::Uncertainty, "uncertainty", "{update_every: 3}");
  RunReport report;
  stage->start(report);
  BlockIndexSet expected;
  for (const auto& p : scene.points.points) expected.insert(scene.map.blockOf(scene.map.voxelIndexOf(p.getVector3fMap().cast<double>())));
  for (int k = 1; k <= 5; ++k) {
    stage->observe(scene.points, Eigen::Isometry3d::Identity());
    BlockIndexSet rescored;
    stage->update(scene.map, rescored);
    if (k == 3) EXPECT_EQ(rescored, expected) << "scan " << k;
    else EXPECT_TRUE(rescored.empty()) << "scan " << k;
  }
  BlockIndexSet flushed;
  stage->flush(scene.map, flushed);  // scans 4 and 5
  EXPECT_EQ(flushed, expected);
  BlockIndexSet again;
  stage->flush(scene.map, again);  // nothing waits any more
  EXPECT_TRUE(again.empty());
  stage->finish();
}

TEST(UncertaintyStage, TheMeshCarriesTheFinalScoresWhicheverTheScoringAndMeshingPeriods) {
  // The corner seen for 5 scans, then a second corner 1.6 m away for 10 more, scored
  // every 4 scans and meshed every 3, as the pipeline chains the stages (scan processor:
  // integrate, score, mesh; after the last scan flush, then finish). The first corner's
  // last hit (scan 5) is scored at scan 8 without the integrator changing its blocks
  // again: its mesh must still be re-made with those scores, so that the final mesh
  // equals a full extraction of the final map, scores included.
  const CornerFromASensor seen{CornerScene()};
  const Eigen::Isometry3d& T_W_L = seen.T_W_L;
  const LabelledCloud& first_L = seen.points_L;
  LabelledCloud second_L = first_L;
  for (auto& p : second_L.points) p.x += 1.6f;  // in the sensor frame, whose axes are the world's
  SemanticMap map(0.05);
  auto tsdf = test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", "{voxel_size: 0.05}");
  auto stage = test::makeStage<Uncertainty>(StageKind::Uncertainty, "uncertainty", "{update_every: 4}");
  auto mesher = test::makeStage<Mesher>(StageKind::Mesher, "marching_cubes", "{update_every: 3}");
  const UncertaintyFeed feed(tsdf.get(), stage.get());
  RunReport report;
  tsdf->start(report);
  stage->start(report);
  mesher->start(report);
  for (int k = 0; k < 15; ++k) {
    const LabelledCloud& points_L = k < 5 ? first_L : second_L;
    BlockIndexSet changed;
    tsdf->integrate(points_L, T_W_L, map, changed);
    feed(points_L, T_W_L);
    stage->update(map, changed);
    mesher->update(map, changed);
  }
  BlockIndexSet rescored;
  stage->flush(map, rescored);
  mesher->update(map, rescored);
  tsdf->finish();
  stage->finish();
  mesher->finish();
  auto full = test::makeStage<Mesher>(StageKind::Mesher, "marching_cubes", "{update_every: 1}");
  full->start(report);
  BlockIndexSet all;
  for (const BlockIndex& b : map.blockIndices()) all.insert(b);
  full->update(map, all);
  const SemanticMesh &a = mesher->mesh(), &b = full->mesh();
  ASSERT_GT(a.vertices.size(), 100u);
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_EQ(a.faces, b.faces);
  int stale = 0, scored_first = 0;
  for (std::size_t i = 0; i < a.vertices.size(); ++i) {
    stale += a.vertices[i].s_sem != b.vertices[i].s_sem || a.vertices[i].s_geom != b.vertices[i].s_geom;
    scored_first += a.vertices[i].x < 1.5f && (b.vertices[i].s_geom > 0.05f || b.vertices[i].s_sem > 0.05f);
  }
  EXPECT_GT(scored_first, 10);  // the first corner has scores that could go stale
  EXPECT_EQ(stale, 0) << "of " << a.vertices.size() << " vertices";
}

TEST(UncertaintyStage, ScoresTheVoxelsAnOutputReadsAndLetsTheOthersWait) {
  // The corner integrated by semantic_tsdf, scored once at the end (update_every beyond
  // the run): with score_read_voxels_only the voxels whose scores reach an output (surface
  // voxels, and the nearer end of each edge the zero level crosses) get exactly the scores
  // of scoring every hit voxel; the other hit voxels keep none, and are counted.
  const CornerFromASensor seen{CornerScene()};
  struct Run {
    SemanticMap map{0.05};
    RunReport report;
  };
  auto run = [&](bool read_only, Run& out) {
    auto tsdf = test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", "{voxel_size: 0.05}");
    auto stage = test::makeStage<Uncertainty>(StageKind::Uncertainty, "uncertainty",
                                              std::string("{update_every: 100, score_read_voxels_only: ") + (read_only ? "true" : "false") + "}");
    const UncertaintyFeed feed(tsdf.get(), stage.get());
    tsdf->start(out.report);
    stage->start(out.report);
    integrateAndScore(*tsdf, *stage, feed, seen, out.map, 8);
    BlockIndexSet rescored;
    stage->flush(out.map, rescored);
    stage->finish();
  };
  Run read_only, every;
  run(true, read_only);
  run(false, every);
  EXPECT_GT(read_only.report.counter("uncertainty.voxels_deferred"), 10);
  EXPECT_EQ(read_only.report.counter("uncertainty.voxel_updates") + read_only.report.counter("uncertainty.voxels_deferred"),
            every.report.counter("uncertainty.voxel_updates"));
  const double half = 0.025;
  int carried = 0, left = 0;
  every.map.forEachBlock([&](const SemanticMap::Block& b) {
    const SemanticMap::Block* mine = read_only.map.find(b.index);
    ASSERT_NE(mine, nullptr);
    for (int i = 0; i < SemanticMap::Block::kVoxels; ++i) {
      const SemanticVoxel &u = b.voxels[static_cast<std::size_t>(i)], &v = mine->voxels[static_cast<std::size_t>(i)];
      if (!(u.weight > 0)) continue;
      const VoxelIndex at = b.index * SemanticMap::kBlockEdge + VoxelIndex(i % 8, i / 8 % 8, i / 64);
      bool reads = std::abs(u.sdf) <= half;
      for (const VoxelIndex& d : {VoxelIndex(1, 0, 0), VoxelIndex(-1, 0, 0), VoxelIndex(0, 1, 0), VoxelIndex(0, -1, 0), VoxelIndex(0, 0, 1),
                                  VoxelIndex(0, 0, -1)}) {
        const SemanticVoxel* n = every.map.voxel(at + d);
        const float phi = n ? n->sdf : 0.0f;
        reads = reads || ((phi < 0) != (u.sdf < 0) && std::abs(u.sdf) <= std::abs(phi));
      }
      if (reads) {
        ++carried;
        EXPECT_EQ(u.s_sem, v.s_sem);
        EXPECT_EQ(u.s_geom, v.s_geom);
      } else if (u.s_sem || u.s_geom) {
        ++left;
        EXPECT_EQ(v.s_sem, 0);  // never scored
        EXPECT_EQ(v.s_geom, 0);
      }
    }
  });
  EXPECT_GT(carried, 50);
  EXPECT_GT(left, 5);
}
