// The label-aware TSDF: fusion rules against hand-computed values (eqs. 2-4) and a plane
// seen head-on.
#include <cmath>
#include <map>
#include <set>
#include <tuple>

#include <gtest/gtest.h>

#include "semantic_tsdf_testing.hpp"
#include "semesh/util/grouped_points.hpp"
#include "stage_factory.hpp"

using namespace semesh;
using namespace semesh::tsdf;

TEST(FusionRules, LognormalIncrementMatchesTheDensity) {
  // r = 0.5 + e^1.5: ln(x) = mu, so z = 0 and eta = 1 / (x sigma sqrt(2 pi)).
  const double x = std::exp(1.5);
  EXPECT_NEAR(lognormalIncrement(0.5 + x, 0.5, 1.5, 1.0), 1.0 / (x * std::sqrt(2 * M_PI)), 1e-12);
  EXPECT_EQ(lognormalIncrement(0.4, 0.5, 1.5, 1.0), 0.0);
  EXPECT_GT(lognormalIncrement(3.0, 0.5, 1.5, 1.0), lognormalIncrement(40.0, 0.5, 1.5, 1.0));
}

TEST(FusionRules, TabulatedIncrementFollowsTheDensityWithinATenthOfAHistogramUnit) {
  // Over ranges inside and beyond the table, for the default and a narrow, near peak.
  for (const auto& [r0, mu, sigma] : {std::tuple{0.5, 1.5, 1.0}, std::tuple{0.0, 0.0, 0.3}, std::tuple{2.0, 2.5, 0.5}}) {
    const ConfidenceTable table(r0, mu, sigma);
    double worst = 0;
    for (int i = 0; i <= 200000; ++i) {
      const double r = i * 1e-3 + 1e-7 * (i % 7);  // 0 .. 200 m, off the table's knots
      const double exact = lognormalIncrement(r, r0, mu, sigma);
      worst = std::max(worst, std::abs(table(r) - exact));
      if (r <= r0) {
        ASSERT_EQ(table(r), 0.0) << r;
      }
    }
    const double unit = 1.0 / SemanticVoxel::kHistScale;
    EXPECT_LT(worst, 0.1 * unit) << "r0 " << r0 << " mu " << mu << " sigma " << sigma;
  }
  EXPECT_EQ(ConfidenceTable(0.5, 1.5, 1.0)(std::nan("")), 0.0);
}

TEST(FusionRules, DynamicTruncationClipsTheProduct) {
  EXPECT_DOUBLE_EQ(rangeMultiplier(5, {10, 30}, {1.0, 1.2, 1.5}), 1.0);
  EXPECT_DOUBLE_EQ(rangeMultiplier(20, {10, 30}, {1.0, 1.2, 1.5}), 1.2);
  EXPECT_DOUBLE_EQ(rangeMultiplier(50, {10, 30}, {1.0, 1.2, 1.5}), 1.5);
  EXPECT_DOUBLE_EQ(dynamicTruncation(0.3, 0.5, 1.0, 0.1, 0.6), 0.15);  // railing, near
  EXPECT_DOUBLE_EQ(dynamicTruncation(0.3, 1.2, 1.5, 0.1, 0.45), 0.45); // wall, far: clipped
  EXPECT_DOUBLE_EQ(dynamicTruncation(0.3, 0.1, 1.0, 0.1, 0.6), 0.1);
}

TEST(FusionRules, WeightsAndDistancesFollowEquations4aTo4e) {
  FusionParams p;  // epsilon 0.1, gamma 1.5, w_max 255
  float phi = 0, w = 0;
  fuse(phi, w, 0.2, 1.0, 0.3, p);  // in the band: w = 1.5, phi = 0.2
  EXPECT_FLOAT_EQ(w, 1.5f);
  EXPECT_FLOAT_EQ(phi, 0.2f);
  fuse(phi, w, -0.2, 1.0, 0.3, p);  // behind: 1 * (0.3 - 0.2) / (0.3 - 0.1) = 0.5, * 1.5 = 0.75
  EXPECT_FLOAT_EQ(w, 2.25f);
  EXPECT_NEAR(phi, (1.5 * 0.2 + 0.75 * -0.2) / 2.25, 1e-6);
  float phi2 = 0.1f, w2 = 254.0f;  // the cap: standard divides by 255.5, the paper by 255
  fuse(phi2, w2, 0.3, 1.0, 0.5, p);
  EXPECT_FLOAT_EQ(w2, 255.0f);
  EXPECT_NEAR(phi2, (1.5 * 0.3 + 254 * 0.1) / 255.5, 1e-6);
  p.normalization = Normalization::Paper;
  float phi3 = 0.1f, w3 = 254.0f;
  fuse(phi3, w3, 0.3, 1.0, 0.5, p);
  EXPECT_NEAR(phi3, (1.5 * 0.3 + 254 * 0.1) / 255.0, 1e-6);
}

namespace {

/// A 0.8 m square of points 2 cm apart on the plane x = 3 m, all of one label.
LabelledCloud patchAtX3(std::uint16_t label) {
  LabelledCloud pts;
  for (int i = -20; i <= 20; ++i)
    for (int j = -20; j <= 20; ++j) {
      LabelledPoint p;
      p.x = 3.0f;
      p.y = 0.02f * i;
      p.z = 0.02f * j;
      p.label = label;
      p.confidence = 0.9f;
      pts.push_back(p);
    }
  return pts;
}

}  // namespace

TEST(SemanticTsdf, PlaneSeenHeadOnGivesItsSignedDistance) {
  // A wall at x = 3 m seen from the origin; semantics off (the baseline).
  auto tsdf = test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", "{semantics: false, voxel_size: 0.1}");
  RunReport report;
  tsdf->start(report);
  const LabelledCloud pts = patchAtX3(kNoLabel);
  SemanticMap map(0.1);
  BlockIndexSet changed;
  for (int k = 0; k < 3; ++k) tsdf->integrate(pts, Eigen::Isometry3d::Identity(), map, changed);
  EXPECT_FALSE(changed.empty());
  // Voxel centres at x = 2.85 and 3.15 on the axis: +0.15 (free side), -0.15 (behind).
  const SemanticVoxel* front = map.voxel(map.voxelIndexOf(Eigen::Vector3d(2.85, 0.05, 0.05)));
  const SemanticVoxel* back = map.voxel(map.voxelIndexOf(Eigen::Vector3d(3.15, 0.05, 0.05)));
  ASSERT_NE(front, nullptr);
  ASSERT_NE(back, nullptr);
  EXPECT_NEAR(front->sdf, 0.15, 0.01);
  EXPECT_NEAR(back->sdf, -0.15, 0.01);
  EXPECT_GT(front->weight, back->weight);  // drop-off behind the surface
  EXPECT_EQ(front->label, kNoLabel);
}

namespace {

/// A square patch of points at x = 3 m, all of one label, seen from the origin three
/// times; returns the weights of the voxels at x = 2.85 (in front) and 3.15 (behind).
std::pair<float, float> frontAndBackWeights(const std::string& params, std::uint16_t label) {
  auto tsdf = test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", params);
  RunReport report;
  tsdf->start(report);
  const LabelledCloud pts = patchAtX3(label);
  SemanticMap map(0.1);
  BlockIndexSet changed;
  for (int k = 0; k < 3; ++k) tsdf->integrate(pts, Eigen::Isometry3d::Identity(), map, changed);
  const SemanticVoxel* front = map.voxel(map.voxelIndexOf(Eigen::Vector3d(2.85, 0.05, 0.05)));
  const SemanticVoxel* back = map.voxel(map.voxelIndexOf(Eigen::Vector3d(3.15, 0.05, 0.05)));
  EXPECT_TRUE(front && back);
  return front && back ? std::make_pair(front->weight, back->weight) : std::make_pair(0.0f, 0.0f);
}

}  // namespace

TEST(SemanticTsdf, FloorsFuseWithoutTheDropOffAndWallsWithIt) {
  // ADE20K: wall (0) keeps eq. 4a, floor (3) does not (its table entry says drop_off: false).
  // Both at mu = mu0 = 0.3 m. The two voxels are crossed by different numbers of rays, so
  // compare ratios: behind the surface at phi = -0.15 eq. 4a scales each update's weight
  // by (0.3 - 0.15) / (0.3 - 0.1) = 0.75, which is what separates a wall from a floor.
  auto ratio = [](const std::pair<float, float>& w) { return w.first > 0 ? w.second / w.first : 0.0f; };
  const float wall = ratio(frontAndBackWeights("{voxel_size: 0.1}", 0));
  const float floor = ratio(frontAndBackWeights("{voxel_size: 0.1}", 3));
  ASSERT_GT(floor, 0.0f);
  EXPECT_NEAR(wall / floor, 0.75, 0.03);
  // The ablation switch puts the drop-off back for every class.
  EXPECT_NEAR(ratio(frontAndBackWeights("{voxel_size: 0.1, class_drop_off: false}", 3)), wall, 1e-6);
  // Without semantics labels are ignored: the baseline drops off everywhere.
  EXPECT_NEAR(ratio(frontAndBackWeights("{voxel_size: 0.1, semantics: false}", 3)), wall, 1e-6);
}

TEST(SemanticTsdf, LabelsAccumulateAndAreNotOverwrittenByUnlabelledPoints) {
  auto tsdf = test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", "{voxel_size: 0.1}");
  RunReport report;
  tsdf->start(report);
  SemanticMap map(0.1);
  BlockIndexSet changed;
  auto scan = [&](std::uint16_t label) {
    LabelledCloud pts;
    LabelledPoint p;
    p.x = 3.05f;
    p.y = 0.05f;
    p.z = 0.05f;
    p.label = label;
    p.confidence = 0.9f;
    pts.push_back(p);
    tsdf->integrate(pts, Eigen::Isometry3d::Identity(), map, changed);
  };
  scan(42);
  scan(42);
  scan(0);
  const SemanticVoxel* v = map.voxel(map.voxelIndexOf(Eigen::Vector3d(3.05, 0.05, 0.05)));
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->label, 42);  // 2 votes against 1
  scan(kNoLabel);
  EXPECT_EQ(v->label, 42);
}

namespace {

/// Does the segment a-b pass through the axis-aligned box [lo, hi]? (slab test)
bool segmentHitsBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  double t0 = 0, t1 = 1;
  const Eigen::Vector3d d = b - a;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (a[k] < lo[k] || a[k] > hi[k]) return false;
      continue;
    }
    double ta = (lo[k] - a[k]) / d[k], tb = (hi[k] - a[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

}  // namespace

TEST(SemanticTsdf, GeometryOnlyEqualsAStraightforwardReferenceTsdf) {
  // A small scene (a wall and a box corner) seen from three poses. The reference visits,
  // for every point, every voxel whose cube its band crosses, and fuses with the same
  // rules; the plugin's voxel traversal must give the same values.
  auto tsdf = test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", "{semantics: false, voxel_size: 0.1, weighting: inv_r2}");
  RunReport report;
  tsdf->start(report);
  SemanticMap map(0.1);
  BlockIndexSet changed;
  std::map<std::tuple<int, int, int>, std::pair<float, float>> ref;
  const double vs = 0.1, mu = 0.3;
  FusionParams fp;
  fp.epsilon = vs;
  for (int pose = 0; pose < 3; ++pose) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(0.13 * pose, -0.21 * pose, 0.07);
    T.linear() = Eigen::AngleAxisd(0.2 * pose, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    LabelledCloud pts;
    for (int i = -15; i <= 15; ++i)
      for (int j = -10; j <= 10; ++j) {
        // World points on the plane x = 2.5 and on a box face y = 0.6, seen from this pose
        // (offsets keep rays off voxel faces, where two traversals may rightly differ).
        const double y = 0.05 * i + 0.00731, z = 0.05 * j + 0.00377;
        const Eigen::Vector3d w = (i + j) % 3 ? Eigen::Vector3d(2.5, y, z) : Eigen::Vector3d(1.5 + 0.03 * i + 0.0019, 0.6, z);
        const Eigen::Vector3d l = T.inverse() * w;
        LabelledPoint p;
        p.x = static_cast<float>(l.x());
        p.y = static_cast<float>(l.y());
        p.z = static_cast<float>(l.z());
        p.label = kNoLabel;
        pts.push_back(p);
      }
    tsdf->integrate(pts, T, map, changed);
    for (const auto& p : pts.points) {
      const Eigen::Vector3d pL = p.getVector3fMap().cast<double>();
      const double r = pL.norm();
      const Eigen::Vector3d pG = T * pL, dir = (pG - T.translation()) / r;
      const Eigen::Vector3d a = pG - mu * dir, b = pG + mu * dir;
      const Eigen::Vector3i lo = Eigen::Vector3i((a.cwiseMin(b) / vs).array().floor().cast<int>()) - Eigen::Vector3i::Ones();
      const Eigen::Vector3i hi = Eigen::Vector3i((a.cwiseMax(b) / vs).array().floor().cast<int>()) + Eigen::Vector3i::Ones();
      for (int x = lo.x(); x <= hi.x(); ++x)
        for (int y = lo.y(); y <= hi.y(); ++y)
          for (int z = lo.z(); z <= hi.z(); ++z) {
            const Eigen::Vector3d cmin = Eigen::Vector3d(x, y, z) * vs, cmax = cmin + Eigen::Vector3d::Constant(vs);
            if (!segmentHitsBox(a, b, cmin, cmax)) continue;
            const Eigen::Vector3d c = cmin + Eigen::Vector3d::Constant(vs / 2);
            const double phi = (pG - c).dot(dir);
            if (std::abs(phi) > mu) continue;
            auto& v = ref[{x, y, z}];
            fuse(v.first, v.second, phi, 1.0 / std::max(r * r, 1e-2), mu, fp);
          }
    }
  }
  std::size_t compared = 0, mismatched = 0;
  for (const auto& [key, val] : ref) {
    const SemanticVoxel* v = map.voxel(VoxelIndex(std::get<0>(key), std::get<1>(key), std::get<2>(key)));
    ASSERT_NE(v, nullptr);
    ++compared;
    if (std::abs(v->sdf - val.first) > 1e-5 || std::abs(v->weight - val.second) > 1e-5) ++mismatched;
  }
  EXPECT_GT(compared, 1000u);
  EXPECT_EQ(mismatched, 0u) << mismatched << " of " << compared;
}

TEST(SemanticTsdf, VoxelIs32BytesAndHistogramsSurviveSaturation) {
  EXPECT_EQ(sizeof(SemanticVoxel), 32u);
  auto tsdf = test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", "{voxel_size: 0.1, use_scores: false}");
  RunReport report;
  tsdf->start(report);
  SemanticMap map(0.1);
  BlockIndexSet changed;
  LabelledCloud pts;
  LabelledPoint p;
  p.x = 4.05f;
  p.y = 0.05f;
  p.z = 0.05f;
  p.confidence = 1.0f;
  pts.push_back(p);
  // 3 votes of class 42 for each vote of class 19, far more than 16 bits of count hold.
  for (int k = 0; k < 2000; ++k) {
    pts[0].label = k % 4 == 3 ? 19 : 42;
    tsdf->integrate(pts, Eigen::Isometry3d::Identity(), map, changed);
  }
  const SemanticVoxel* v = map.voxel(map.voxelIndexOf(Eigen::Vector3d(4.05, 0.05, 0.05)));
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->label, 42);
  float c42 = 0, c19 = 0;
  for (int k = 0; k < kLabelSlots; ++k) {
    if (v->hist_label[static_cast<std::size_t>(k)] == 42) c42 = v->count(k);
    if (v->hist_label[static_cast<std::size_t>(k)] == 19) c19 = v->count(k);
  }
  EXPECT_NEAR(c42 / c19, 3.0, 0.1);
}

TEST(SemanticTsdf, MaskScoresOutsideZeroToOneAreClampedAndCounted) {
  // A mask source on another scale (percent, logits) or a broken one (NaN): each such
  // labelled point votes with its score clamped into [0, 1] and is counted. (A score of
  // 100 once made one vote larger than a histogram slot, and the halving loop never ended.)
  auto tsdf = test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", "{voxel_size: 0.1}");
  RunReport report;
  tsdf->start(report);
  SemanticMap map(0.1);
  BlockIndexSet changed;
  LabelledCloud pts = patchAtX3(7);
  const float scores[] = {100.0f, -1.0f, NAN, INFINITY, 1e30f};
  for (std::size_t k = 0; k < pts.size(); ++k) pts.points[k].confidence = scores[k % 5];
  for (int scan = 0; scan < 3; ++scan) tsdf->integrate(pts, Eigen::Isometry3d::Identity(), map, changed);
  EXPECT_EQ(report.counter("integrator.mask_scores_outside_0_1"), static_cast<std::int64_t>(3 * pts.size()));
  const SemanticVoxel* v = map.voxel(map.voxelIndexOf(Eigen::Vector3d(3.0, 0.0, 0.0)));
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->label, 7);  // the clamped scores still vote
  // The histogram itself takes any increment: at most a full slot.
  SemanticVoxel w;
  tsdf::addToHistogram(w, 3, 1e9f);
  tsdf::addToHistogram(w, 3, NAN);
  EXPECT_EQ(w.label, 3);
  EXPECT_EQ(w.hist_count[0], 0xFFFF);
}

TEST(SemanticTsdf, AThinClassTakesAVoxelOnAShareOfTheVotes) {
  // A post's voxel: the wall's mask covers the post in most views, the railing's in some.
  tsdf::LabelRule rule;
  rule.thin.assign(0x10000, 0);
  rule.thin[38] = 1;
  auto voxel = [](const tsdf::LabelRule& r, float wall_votes, float railing_votes, float bench_votes) {
    SemanticVoxel v;
    tsdf::addToHistogram(v, 0, wall_votes, r);
    tsdf::addToHistogram(v, 38, railing_votes, r);
    if (bench_votes > 0) tsdf::addToHistogram(v, 69, bench_votes, r);
    return v.label;
  };
  rule.thin_share = 0.4f;
  EXPECT_EQ(voxel(rule, 6, 4, 0), 38);  // 40 % of the votes
  EXPECT_EQ(voxel(rule, 6, 3, 0), 0);   // 33 %: the majority
  EXPECT_EQ(voxel(rule, 1, 6, 0), 38);  // the majority anyway
  // A non-thin minority does not win that way, and does not change the share's base.
  EXPECT_EQ(voxel(rule, 5, 1, 4), 0);
  EXPECT_EQ(voxel(rule, 3, 4, 3), 38);
  rule.thin_share = 0;  // the plain argmax
  EXPECT_EQ(voxel(rule, 6, 4, 0), 0);
  EXPECT_EQ(voxel(tsdf::LabelRule{}, 6, 5.9f, 0), 0);
}

TEST(SemanticTsdf, RefusesToGrowBeyondTheMemoryBudget) {
  auto tsdf = test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", "{voxel_size: 0.05, memory_budget_mb: 1}");
  RunReport report;
  tsdf->start(report);
  SemanticMap map(0.05);
  BlockIndexSet changed;
  LabelledCloud pts;
  for (int i = 0; i < 400; ++i) {
    LabelledPoint p;
    p.x = 5.0f + 0.5f * static_cast<float>(i % 20);
    p.y = 0.5f * static_cast<float>(i / 20);
    p.z = 0.3f;
    p.label = kNoLabel;
    pts.push_back(p);
  }
  try {
    tsdf->integrate(pts, Eigen::Isometry3d::Identity(), map, changed);
    FAIL() << "no error beyond the budget";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("memory_budget_mb"), std::string::npos) << e.what();
  }
  EXPECT_LE(map.blockCount() * sizeof(SemanticMap::Block), 1024u * 1024u);
}

TEST(SemanticTsdf, HandsOnItsPointsGroupedByBlockAndVoxel) {
  // Two walls (x = 3 and y = -2.5, across several blocks) seen from a moved, turned
  // sensor, plus points it must leave out: no return, too close, too far. `merged` moves
  // each voxel's first point to the voxel's mean for its band; what it hands on must
  // still be the points themselves.
  for (const char* strategy : {"simple", "merged", "fast"}) {
    SCOPED_TRACE(strategy);
    auto tsdf = test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf",
                                            std::string("{voxel_size: 0.1, strategy: ") + strategy + "}");
    auto* source = dynamic_cast<GroupedPointsSource*>(tsdf.get());
    ASSERT_NE(source, nullptr);
    EXPECT_EQ(source->groupedPoints(), nullptr);  // not kept unless asked for
    ASSERT_TRUE(source->keepGroupedPoints());
    RunReport report;
    tsdf->start(report);
    LabelledCloud pts = patchAtX3(3);
    for (int i = -30; i <= 30; ++i)
      for (int j = -10; j <= 10; ++j) {
        LabelledPoint p = pts.points.front();  // every field set, as patchAtX3 sets them
        p.x = 0.03f * i;
        p.y = -2.5f;
        p.z = 0.03f * j;
        pts.push_back(p);
      }
    const std::size_t valid = pts.size();
    for (const Eigen::Vector3f& q : {Eigen::Vector3f(NAN, 0, 0), Eigen::Vector3f(0.1f, 0, 0), Eigen::Vector3f(500, 0, 0)}) {
      LabelledPoint p = pts.points.front();
      p.getVector3fMap() = q;
      pts.push_back(p);
    }
    Eigen::Isometry3d T_W_L = Eigen::Isometry3d::Identity();
    T_W_L.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.2, 0.3, 1).normalized()).toRotationMatrix();
    T_W_L.translation() = Eigen::Vector3d(1.3, -0.7, 0.45);
    SemanticMap map(0.1);
    BlockIndexSet changed;
    tsdf->integrate(pts, T_W_L, map, changed);
    const GroupedScanPoints* g = source->groupedPoints();
    ASSERT_NE(g, nullptr);
    ASSERT_EQ(g->points.size(), valid);
    ASSERT_EQ(g->starts.size(), g->blocks.size() + 1);
    EXPECT_GT(g->blocks.size(), 4u);
    EXPECT_EQ(g->starts.front(), 0u);
    EXPECT_EQ(g->starts.back(), valid);
    // Every valid point once, in its voxel: each world point is found (within float
    // rounding) as its group's block + its voxel's centre + its offset, inside the voxel.
    std::vector<Eigen::Vector3d> expected;
    for (std::size_t k = 0; k < valid; ++k) expected.push_back(T_W_L * pts.points[k].getVector3fMap().cast<double>());
    std::vector<Eigen::Vector3d> found;
    std::set<std::tuple<int, int, int>> blocks;
    for (std::size_t b = 0; b < g->blocks.size(); ++b) {
      EXPECT_TRUE(blocks.insert({g->blocks[b].x(), g->blocks[b].y(), g->blocks[b].z()}).second) << "block listed twice";
      for (std::uint32_t k = g->starts[b]; k < g->starts[b + 1]; ++k) {
        const GroupedScanPoints::Point& p = g->points[k];
        if (k > g->starts[b]) {
          EXPECT_LE(g->points[k - 1].local, p.local) << "a group's points are sorted by voxel";
        }
        EXPECT_LE(p.offset.cwiseAbs().maxCoeff(), 0.05f + 1e-6f);
        const Eigen::Vector3i voxel = g->blocks[b] * 8 + Eigen::Vector3i(p.local & 7, (p.local >> 3) & 7, p.local >> 6);
        found.push_back(map.voxelCenter(voxel) + p.offset.cast<double>());
      }
    }
    // Each expected point has a found one within rounding, and no found point is used twice.
    std::vector<char> used(found.size(), 0);
    double worst = 0;
    for (const Eigen::Vector3d& e : expected) {
      std::size_t best = 0;
      double best_d = INFINITY;
      for (std::size_t k = 0; k < found.size(); ++k)
        if (!used[k] && (found[k] - e).squaredNorm() < best_d) best_d = (found[k] - e).squaredNorm(), best = k;
      used[best] = 1;
      worst = std::max(worst, std::sqrt(best_d));
    }
    EXPECT_LT(worst, 1e-6);
  }
}

TEST(SemanticTsdf, RefusesAMapOfAnotherVoxelSize) {
  auto tsdf = test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", "{voxel_size: 0.1}");
  RunReport report;
  tsdf->start(report);
  SemanticMap map(0.05);
  BlockIndexSet changed;
  EXPECT_THROW(tsdf->integrate(patchAtX3(kNoLabel), Eigen::Isometry3d::Identity(), map, changed), Error);
  EXPECT_EQ(map.blockCount(), 0u);
}

TEST(SemanticTsdf, ABudgetTheMachineCannotGiveIsRefusedBeforeTheFirstScan) {
  // A budget past the memory ran for minutes, then ended in a bare std::bad_alloc.
  auto huge = test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", "{voxel_size: 0.05, memory_budget_mb: 1.0e7}");
  RunReport report;
  try {
    huge->start(report);
    FAIL() << "a 10 TiB budget was accepted";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'integrator.memory_budget_mb': the map may grow to 10000000 MiB"), std::string::npos) << what;
    EXPECT_NE(what.find("but this process can have only"), std::string::npos) << what;
    EXPECT_NE(what.find("set integrator.memory_budget_mb to at most"), std::string::npos) << what;
  }
  // A budget that fits starts, and the estimate is in the report: the map, plus 2 kB per
  // 16 kB block for its mesh and indexes, plus 512 MiB for the rest.
  auto fits = test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", "{voxel_size: 0.05, memory_budget_mb: 256}");
  RunReport ok;
  fits->start(ok);
  const auto estimate = ok.toJson()["memory_estimate"];
  EXPECT_DOUBLE_EQ(estimate["map_budget_mib"].get<double>(), 256.0);
  EXPECT_NEAR(estimate["total_mib"].get<double>(), 256.0 + 256.0 * 2048.0 / sizeof(SemanticMap::Block) + 512.0, 1e-6);
  EXPECT_GT(estimate["available_mib"].get<double>(), estimate["total_mib"].get<double>());
  EXPECT_FALSE(estimate["automatic"].get<bool>());
  // The default (0) takes what fits: its estimate is within what was available.
  auto automatic = test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", "{voxel_size: 0.05}");
  RunReport a;
  automatic->start(a);
  const auto chosen = a.toJson()["memory_estimate"];
  EXPECT_TRUE(chosen["automatic"].get<bool>());
  EXPECT_GE(chosen["map_budget_mib"].get<double>(), 64.0);
  EXPECT_LE(chosen["total_mib"].get<double>(), 0.75 * chosen["available_mib"].get<double>() + 256.0);  // others may allocate meanwhile
}
