// Class-adaptive resolution in the semantic TSDF: where the fused labels show a fine class
// (a railing post before a wall), blocks are refined to half the voxel edge, only there,
// the post's surface is sharper on the fine level, and threads do not change the map.
#include <cmath>

#include <gtest/gtest.h>

#include "same_voxels.hpp"
#include "semantic_tsdf_testing.hpp"
#include "stage_factory.hpp"

using namespace semesh;
using semesh::test::sameVoxels;

namespace {

constexpr std::uint16_t kWall = 0, kRailing = 38;  // ADE20K ids; railing has `resolution: fine`
const Eigen::Vector2d kPost(3.0, 0.23);             // a vertical post of radius 3 cm, z in [0, 1.5]
constexpr double kPostRadius = 0.03, kWallX = 4.0;

/// A LiDAR scan from `origin` (world-aligned frame): rays 0.25 degrees apart hit the post
/// (railing) or the wall x = 4 m (wall), whichever is nearer.
LabelledCloud postScan(const Eigen::Vector3d& origin) {
  LabelledCloud pts;
  for (double az = -25.0; az <= 25.0; az += 0.25)
    for (double el = -15.0; el <= 15.0; el += 0.5) {
      const double a = az * M_PI / 180, e = el * M_PI / 180;
      const Eigen::Vector3d d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
      double t = (kWallX - origin.x()) / d.x();
      std::uint16_t label = kWall;
      // The post: |(o + t d - c)_xy| = r.
      const Eigen::Vector2d o = origin.head<2>() - kPost, dxy = d.head<2>();
      const double A = dxy.squaredNorm(), B = 2 * o.dot(dxy), C = o.squaredNorm() - kPostRadius * kPostRadius;
      const double disc = B * B - 4 * A * C;
      if (disc >= 0) {
        const double tp = (-B - std::sqrt(disc)) / (2 * A);
        const double z = origin.z() + tp * d.z();
        if (tp > 0 && tp < t && z >= 0 && z <= 1.5) {
          t = tp;
          label = kRailing;
        }
      }
      const Eigen::Vector3d p = t * d;  // in the scan's frame (origin at the sensor)
      LabelledPoint q;
      q.x = static_cast<float>(p.x());
      q.y = static_cast<float>(p.y());
      q.z = static_cast<float>(p.z());
      q.label = label;
      q.confidence = 0.9f;
      pts.push_back(q);
    }
  return pts;
}

std::unique_ptr<Integrator> makeTsdf(const std::string& extra) {
  return test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", "{voxel_size: 0.1" + extra + "}");
}

/// Ten scans from a sensor moving sideways before the post.
SemanticMap integratePost(Integrator& tsdf, RunReport& report, BlockIndexSet* changed_out = nullptr) {
  tsdf.start(report);
  SemanticMap map(0.1);
  BlockIndexSet changed;
  for (int k = 0; k < 10; ++k) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(0.1 * k, -0.6 + 0.12 * k, 0.8);
    tsdf.integrate(postScan(T.translation()), T, map, changed);
  }
  tsdf.flush(map, changed);
  if (changed_out) *changed_out = changed;
  return map;
}

/// Where the signed distance along the line y, z = 0.8 crosses zero in front of the post's
/// axis, from the voxel centres of `level` (linear between neighbours); NaN: nowhere.
double frontCrossing(const SemanticMap& level, double y) {
  const double step = level.voxelSize();
  for (double x = kPost.x() - 0.4; x < kPost.x(); x += step) {
    const Eigen::Vector3d a(x, y, 0.8);
    const VoxelIndex va = level.voxelIndexOf(a), vb = va + VoxelIndex::UnitX();
    const SemanticVoxel* sa = level.voxel(va);
    const SemanticVoxel* sb = level.voxel(vb);
    if (!sa || !sb || !(sa->weight > 0) || !(sb->weight > 0)) continue;
    if (sa->sdf >= 0 && sb->sdf < 0) return level.voxelCenter(va).x() + step * sa->sdf / (sa->sdf - sb->sdf);
  }
  return NAN;
}

}  // namespace

TEST(FineLevel, RefinesTheBlocksAroundTheLabelledPostOnly) {
  RunReport report;
  auto tsdf = makeTsdf(", fine_level: true");
  BlockIndexSet changed;
  const SemanticMap map = integratePost(*tsdf, report, &changed);
  ASSERT_NE(map.fine(), nullptr);
  ASSERT_GT(map.fine()->blockCount(), 0u);
  EXPECT_GT(report.counter("integrator.fine_level_blocks_refined"), 0);
  EXPECT_GT(report.counter("integrator.fine_level_points"), 0);
  std::size_t far = 0;
  map.fine()->forEachBlock([&](const SemanticMap::Block& f) {
    // Fine block f spans fine voxels 8 f .. 8 f + 7, centred at (u + 1) * 5 cm.
    const Eigen::Vector3d centre = ((f.index * 8).cast<double>().array() + 4.5) * map.fine()->voxelSize();
    if ((centre.head<2>() - kPost).norm() > 1.3) ++far;
    EXPECT_NE(map.find(BlockIndex(f.index.x() >> 1, f.index.y() >> 1, f.index.z() >> 1)), nullptr) << "a fine block outside the coarse map";
  });
  EXPECT_EQ(far, 0u) << "fine blocks away from the post (the wall is not refined)";
  EXPECT_LT(map.fine()->blockCount(), map.blockCount() * 8 / 4) << "most of the map stays coarse";
}

TEST(FineLevel, ThePostsSurfaceIsSharperOnTheFineLevel) {
  RunReport report;
  auto tsdf = makeTsdf(", fine_level: true");
  const SemanticMap map = integratePost(*tsdf, report);
  ASSERT_NE(map.fine(), nullptr);
  // Through the post's axis and 2 cm beside it the fine level finds the surface; 5 cm
  // beside it (past the 3 cm radius) there is no surface before the wall. One 10 cm voxel
  // cannot tell these lines apart.
  for (const double dy : {0.0, 0.02}) {
    const double truth = kPost.x() - std::sqrt(kPostRadius * kPostRadius - dy * dy);
    const double fine = frontCrossing(*map.fine(), kPost.y() + dy);
    ASSERT_FALSE(std::isnan(fine)) << dy;
    EXPECT_NEAR(fine, truth, 0.015) << dy;  // under a third of a fine voxel
  }
  EXPECT_TRUE(std::isnan(frontCrossing(*map.fine(), kPost.y() + 0.05)));
  EXPECT_FALSE(std::isnan(frontCrossing(map, kPost.y() + 0.05))) << "the coarse level blurs the post over its voxel";
}

TEST(FineLevel, OffByDefaultAndWithoutSemantics) {
  for (const std::string& extra : {std::string(""), std::string(", fine_level: true, semantics: false")}) {
    RunReport report;
    auto tsdf = makeTsdf(extra);
    const SemanticMap map = integratePost(*tsdf, report);
    EXPECT_EQ(map.fine(), nullptr) << extra;
  }
}

TEST(FineLevel, OneAndTwoThreadsGiveTheSameLevels) {
  RunReport r1, r2;
  auto one = makeTsdf(", fine_level: true, threads: 1");
  auto two = makeTsdf(", fine_level: true, threads: 2");
  const SemanticMap a = integratePost(*one, r1), b = integratePost(*two, r2);
  ASSERT_NE(a.fine(), nullptr);
  ASSERT_NE(b.fine(), nullptr);
  EXPECT_TRUE(sameVoxels(a, b));
  EXPECT_TRUE(sameVoxels(*a.fine(), *b.fine()));
}

TEST(FineLevel, TheBudgetStopsRefinementWithAWarningNotAnError) {
  // Enough for the coarse map of these scans, not for its refinement.
  RunReport probe;
  auto sizing = makeTsdf("");
  const std::size_t coarse_blocks = integratePost(*sizing, probe).blockCount();
  const double mib = (coarse_blocks + 4) * sizeof(SemanticMap::Block) / (1024.0 * 1024.0);
  RunReport report;
  auto tsdf = makeTsdf(", fine_level: true, memory_budget_mb: " + std::to_string(mib));
  const SemanticMap map = integratePost(*tsdf, report);
  EXPECT_GT(report.counter("integrator.fine_level_refinements_over_budget"), 0);
  EXPECT_LE(map.blockCount() + (map.fine() ? map.fine()->blockCount() : 0), coarse_blocks + 4);
}

TEST(FineLevel, AFineClassBandStopsTwoFineVoxelsBehindItsHit) {
  // The post's rays hit its front at x = 2.97 m; a railing band (15 cm here) would reach
  // x = 3.12. Limited to two fine voxels it stops at 3.07: the fine voxel centred at 3.10
  // gets less of the post's bands, and the front stays where it was.
  RunReport limited_report, full_report;
  auto limited = makeTsdf(", fine_level: true");
  auto full = makeTsdf(", fine_level: true, fine_behind_voxels: 100");
  const SemanticMap a = integratePost(*limited, limited_report), b = integratePost(*full, full_report);
  ASSERT_NE(a.fine(), nullptr);
  ASSERT_NE(b.fine(), nullptr);
  const Eigen::Vector3d behind(3.10, kPost.y(), 0.8);
  const SemanticVoxel* va = a.fine()->voxel(a.fine()->voxelIndexOf(behind));
  const SemanticVoxel* vb = b.fine()->voxel(b.fine()->voxelIndexOf(behind));
  ASSERT_NE(va, nullptr);
  ASSERT_NE(vb, nullptr);
  EXPECT_LT(va->weight, vb->weight);
  EXPECT_GE(va->sdf, vb->sdf) << "less of the post's negative band behind it";
  EXPECT_NEAR(frontCrossing(*a.fine(), kPost.y()), frontCrossing(*b.fine(), kPost.y()), 0.01);
}

TEST(FineLevel, ARefinedVoxelStartsWithItsCoarseNeighboursVotes) {
  // Checked right after the scan that first refines, before any fine vote: each fine
  // voxel holds the weighted sum (trilinear, 1 or 1/2 per axis) of the label votes of the
  // coarse points around it, not one neighbour's: a voxel between voxels of two classes
  // starts with both.
  RunReport report;
  auto tsdf = makeTsdf(", fine_level: true");
  tsdf->start(report);
  SemanticMap map(0.1);
  BlockIndexSet changed;
  for (int k = 0; k < 10 && !(map.fine() && map.fine()->blockCount() > 0); ++k) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(0.1 * k, -0.6 + 0.12 * k, 0.8);
    // A mask's boundary error: in the first scan the wall's segment covers the post, so the
    // second one refines (one scan's rays give a voxel weight enough).
    LabelledCloud scan = postScan(T.translation());
    for (LabelledPoint& q : scan.points)
      if (q.label == kRailing && k == 0) q.label = kWall;
    tsdf->integrate(scan, T, map, changed);
  }
  ASSERT_TRUE(map.fine() && map.fine()->blockCount() > 0);
  std::size_t checked = 0, mixed = 0;
  map.fine()->forEachBlock([&](const SemanticMap::Block& b) {
    for (int z = 0; z < 8; ++z)
      for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
          const SemanticVoxel& f = b.at(x, y, z);
          if (!(f.weight > 0)) continue;
          const VoxelIndex u = 8 * b.index + VoxelIndex(x, y, z);
          std::map<std::uint16_t, double> expected;
          for (int dz = 0; dz <= (u.z() & 1); ++dz)
            for (int dy = 0; dy <= (u.y() & 1); ++dy)
              for (int dx = 0; dx <= (u.x() & 1); ++dx) {
                const SemanticVoxel* c = map.voxel(VoxelIndex(u.x() >> 1, u.y() >> 1, u.z() >> 1) + VoxelIndex(dx, dy, dz));
                if (!c || !(c->weight > 0)) continue;
                const double w = 1.0 / static_cast<double>(1 << ((u.x() & 1) + (u.y() & 1) + (u.z() & 1)));
                for (int s = 0; s < kLabelSlots; ++s)
                  if (c->hist_count[static_cast<std::size_t>(s)] > 0) expected[c->hist_label[static_cast<std::size_t>(s)]] += w * c->hist_count[static_cast<std::size_t>(s)];
              }
          if (expected.size() > static_cast<std::size_t>(kLabelSlots)) continue;  // only the strongest four are kept
          std::map<std::uint16_t, double> got;
          for (int s = 0; s < kLabelSlots; ++s)
            if (f.hist_count[static_cast<std::size_t>(s)] > 0) got[f.hist_label[static_cast<std::size_t>(s)]] = f.hist_count[static_cast<std::size_t>(s)];
          ASSERT_EQ(got.size(), expected.size()) << u.transpose();
          for (const auto& [label, count] : expected) EXPECT_NEAR(got[label], std::max(1.0, count), 0.5 + 1e-9) << u.transpose() << " label " << label;
          mixed += expected.size() > 1;
          ++checked;
        }
  });
  EXPECT_GT(checked, 100u);
  EXPECT_GT(mixed, 0u) << "no fine voxel between coarse voxels of different classes";
}
