// The semantic TSDF's strategies, threads, space carving and bad scans (instances: test_instances.cpp).
#include <cstring>
#include <limits>
#include <set>

#include <gtest/gtest.h>

#include "semantic_tsdf_testing.hpp"
#include "stage_factory.hpp"
#include "wall_scan.hpp"

using namespace semesh;
using namespace semesh::tsdf;

namespace {

/// A room of labelled points (walls of class 0, floor 3, a "thing" box of class 69 with
/// mask instance 7) seen from `origin` in a world-aligned LiDAR frame.
LabelledCloud roomScan(const Eigen::Vector3d& origin, int density = 1) {
  LabelledCloud pts;
  auto add = [&](const Eigen::Vector3d& w, std::uint16_t label, std::uint32_t inst) {
    const Eigen::Vector3d l = w - origin;
    LabelledPoint p;
    p.x = static_cast<float>(l.x());
    p.y = static_cast<float>(l.y());
    p.z = static_cast<float>(l.z());
    p.label = label;
    p.instance = inst;
    p.confidence = 0.9f;
    pts.push_back(p);
  };
  const double step = 0.04 / density;
  for (double a = -3.0; a <= 3.0; a += step)
    for (double h = 0.0; h <= 2.5; h += step) {
      add({4.0 + 0.01 * std::sin(7 * a), a + 0.003, h + 0.0021}, 0, 1);  // wall, mask segment 1
      add({a + 0.0017, 3.5, h + 0.0013}, 0, 2);                           // side wall, segment 2
    }
  for (double x = -3.0; x <= 4.0; x += step)
    for (double y = -3.0; y <= 3.5; y += step) add({x + 0.0011, y + 0.0007, 0.0}, 3, 3);
  for (double y = -0.5; y <= 0.5; y += step)
    for (double h = 0.0; h <= 0.8; h += step) add({2.0, y + 0.0019, h + 0.0023}, 69, 7);  // box face
  return pts;
}

std::unique_ptr<Integrator> makeTsdf(const std::string& yaml) {
  return test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", yaml);
}

SemanticMap integrateSequence(Integrator& tsdf, RunReport& report) {
  tsdf.start(report);
  SemanticMap map(0.1);
  BlockIndexSet changed;
  for (int k = 0; k < 4; ++k) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(0.3 * k, -0.2 * k, 1.2);
    tsdf.integrate(roomScan(T.translation()), T, map, changed);
  }
  tsdf.flush(map, changed);  // the end-of-run instance folding, under the same threads
  return map;
}

/// Byte-wise equality of two maps (same blocks, same voxel bytes).
bool identicalMaps(const SemanticMap& a, const SemanticMap& b, std::string& why) {
  if (a.blockCount() != b.blockCount()) {
    why = "block counts " + std::to_string(a.blockCount()) + " vs " + std::to_string(b.blockCount());
    return false;
  }
  bool same = true;
  a.forEachBlock([&](const SemanticMap::Block& blk) {
    const SemanticMap::Block* other = b.find(blk.index);
    if (!other) {
      same = false;
      why = "a block is missing";
    } else if (std::memcmp(blk.voxels.data(), other->voxels.data(), sizeof(blk.voxels)) != 0) {
      same = false;
      why = "voxel bytes differ";
    }
  });
  return same;
}

}  // namespace

class StrategyTest : public ::testing::TestWithParam<std::string> {};

TEST_P(StrategyTest, OneAndTwoThreadsGiveByteIdenticalMaps) {
  const std::string base = "{voxel_size: 0.1, space_carving: true, strategy: " + GetParam() + ", threads: ";
  RunReport r1, r2;
  auto one = makeTsdf(base + "1}");
  auto two = makeTsdf(base + "2}");
  const SemanticMap a = integrateSequence(*one, r1);
  const SemanticMap b = integrateSequence(*two, r2);
  EXPECT_GT(a.blockCount(), 50u);
  std::string why;
  EXPECT_TRUE(identicalMaps(a, b, why)) << why;
  EXPECT_EQ(r1.counter("integrator.voxel_updates"), r2.counter("integrator.voxel_updates"));
}

TEST_P(StrategyTest, AWallSeenHeadOnGetsItsSignedDistance) {
  auto tsdf = makeTsdf("{semantics: false, voxel_size: 0.1, strategy: " + GetParam() + "}");
  RunReport report;
  tsdf->start(report);
  SemanticMap map(0.1);
  BlockIndexSet changed;
  LabelledCloud pts;
  for (int i = -20; i <= 20; ++i)
    for (int j = -20; j <= 20; ++j) {
      LabelledPoint p;
      p.x = 3.0f;
      p.y = 0.02f * i + 0.001f;
      p.z = 0.02f * j + 0.001f;
      p.label = kNoLabel;
      pts.push_back(p);
    }
  for (int k = 0; k < 3; ++k) tsdf->integrate(pts, Eigen::Isometry3d::Identity(), map, changed);
  const SemanticVoxel* front = map.voxel(map.voxelIndexOf(Eigen::Vector3d(2.85, 0.05, 0.05)));
  const SemanticVoxel* back = map.voxel(map.voxelIndexOf(Eigen::Vector3d(3.15, 0.05, 0.05)));
  ASSERT_NE(front, nullptr);
  ASSERT_NE(back, nullptr);
  EXPECT_NEAR(front->sdf, 0.15, 0.01);
  EXPECT_NEAR(back->sdf, -0.15, 0.01);
  if (GetParam() == "fast") {
    EXPECT_GT(report.counter("integrator.rays_skipped_fast"), 0);
  }
}

INSTANTIATE_TEST_SUITE_P(Strategies, StrategyTest, ::testing::Values("simple", "merged", "fast"));

TEST(SemanticTsdf, SpaceCarvingClearsASurfaceThatMovedAway) {
  for (const bool carving : {false, true}) {
    auto tsdf = makeTsdf(std::string("{semantics: false, voxel_size: 0.1, space_carving: ") + (carving ? "true" : "false") + "}");
    RunReport report;
    tsdf->start(report);
    SemanticMap map(0.1);
    BlockIndexSet changed;
    auto wall = [](float x) {
      LabelledCloud pts;
      for (int i = -20; i <= 20; ++i)
        for (int j = -20; j <= 20; ++j) {
          LabelledPoint p;
          p.x = x;
          p.y = 0.02f * i + 0.001f;
          p.z = 0.02f * j + 0.001f;
          p.label = kNoLabel;
          pts.push_back(p);
        }
      return pts;
    };
    for (int k = 0; k < 3; ++k) tsdf->integrate(wall(3.0f), Eigen::Isometry3d::Identity(), map, changed);
    for (int k = 0; k < 20; ++k) tsdf->integrate(wall(5.0f), Eigen::Isometry3d::Identity(), map, changed);
    const SemanticVoxel* old_back = map.voxel(map.voxelIndexOf(Eigen::Vector3d(3.05, 0.05, 0.05)));
    ASSERT_NE(old_back, nullptr);
    if (carving) {
      EXPECT_GT(old_back->sdf, 0.0f) << "the old wall is still there";
      EXPECT_GT(report.counter("integrator.carving_updates"), 0);
    } else {
      EXPECT_LT(old_back->sdf, 0.0f);
    }
  }
}

TEST(SemanticTsdf, ASensorInsideAWallAndBadPointsAreCountedNotFatal) {
  auto tsdf = makeTsdf("{voxel_size: 0.1, space_carving: true}");
  RunReport report;
  tsdf->start(report);
  SemanticMap map(0.1);
  BlockIndexSet changed;
  tsdf->integrate(test::wallScan(0, 1, 1), Eigen::Isometry3d::Identity(), map, changed);
  // The next scan's origin lies just behind the wall surface (an odometry failure).
  Eigen::Isometry3d inside = Eigen::Isometry3d::Identity();
  inside.translation() = Eigen::Vector3d(3.12, 0.05, 0.05);
  LabelledCloud pts = test::wallScan(0, 1, 1);
  LabelledPoint nan_point = pts[0];
  nan_point.x = std::numeric_limits<float>::quiet_NaN();
  pts.push_back(nan_point);
  LabelledPoint far_point = pts[0];
  far_point.x = 1e6f;
  pts.push_back(far_point);
  EXPECT_NO_THROW(tsdf->integrate(pts, inside, map, changed));
  EXPECT_EQ(report.counter("integrator.scans_with_origin_behind_a_surface"), 1);
  EXPECT_EQ(report.counter("integrator.points_out_of_range"), 2);
}
