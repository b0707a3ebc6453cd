// The facing rule (facing_check.hpp): a road label above the sensor, or a ceiling label
// below it, is dropped before it votes, in the integrator and its reference alike.
#include <gtest/gtest.h>

#include "facing_check.hpp"
#include "semantic_tsdf_testing.hpp"
#include "stage_factory.hpp"
#include "wall_scan.hpp"

using namespace semesh;
using namespace semesh::tsdf;
using semesh::test::wallScan;

namespace {

constexpr std::uint16_t kWall = 0, kFloor = 3, kCeiling = 5, kRoad = 6;  // ADE20K

std::unique_ptr<Integrator> makeTsdf(const std::string& yaml) {
  return test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", yaml);
}

struct Fused {
  std::uint16_t upper = 0, lower = 0;  ///< labels of a voxel 0.35 m above and below the sensor
  std::int64_t dropped = 0;
};

/// A wall 3 m ahead whose every point the masks call `label`, fused once.
Fused fuseWallLabelled(std::uint16_t label, const std::string& yaml) {
  auto tsdf = makeTsdf(yaml);
  RunReport report;
  tsdf->start(report);
  SemanticMap map(0.1);
  BlockIndexSet changed;
  tsdf->integrate(wallScan(label, 1, 1), Eigen::Isometry3d::Identity(), map, changed);
  const SemanticVoxel* upper = map.voxel(map.voxelIndexOf(Eigen::Vector3d(3.05, 0.05, 0.35)));
  const SemanticVoxel* lower = map.voxel(map.voxelIndexOf(Eigen::Vector3d(3.05, 0.05, -0.35)));
  EXPECT_TRUE(upper && lower && upper->weight > 0 && lower->weight > 0);  // geometry is fused either way
  if (!upper || !lower) return {};
  return {upper->label, lower->label, report.counter("integrator.labels_against_facing")};
}

std::int64_t pointsAbove(const LabelledCloud& pts) {
  std::int64_t n = 0;
  for (const LabelledPoint& p : pts) n += p.z > 0;
  return n;
}

}  // namespace

TEST(FacingCheck, RoadsLieBelowTheSensorAndCeilingsAboveIt) {
  const FacingCheck check(ClassTable::ade20k(), Eigen::Vector3d(0, 0, 2));  // any length
  const Eigen::Vector3d sensor(1, 2, 1.5);
  EXPECT_TRUE(check.enabled());
  EXPECT_TRUE(check.contradicts(kRoad, Eigen::Vector3d(5, 2, 1.6), sensor));
  EXPECT_FALSE(check.contradicts(kRoad, Eigen::Vector3d(5, 2, 0.0), sensor));
  // A floor may be a gallery's slab seen from below: never ruled out by default.
  EXPECT_FALSE(check.contradicts(kFloor, Eigen::Vector3d(5, 2, 4.0), sensor));
  EXPECT_TRUE(check.contradicts(kCeiling, Eigen::Vector3d(5, 2, 1.4), sensor));
  EXPECT_FALSE(check.contradicts(kCeiling, Eigen::Vector3d(5, 2, 4.0), sensor));
  EXPECT_FALSE(check.contradicts(kWall, Eigen::Vector3d(5, 2, 9.0), sensor));
  EXPECT_FALSE(check.contradicts(kNoLabel, Eigen::Vector3d(5, 2, 9.0), sensor));
  EXPECT_FALSE(check.contradicts(60000, Eigen::Vector3d(5, 2, 9.0), sensor));  // outside the table
  // Up along -y (a frame whose y points down, as a camera's does).
  const FacingCheck y_down(ClassTable::ade20k(), Eigen::Vector3d(0, -1, 0));
  EXPECT_TRUE(y_down.contradicts(kRoad, Eigen::Vector3d(0, -1, 0), Eigen::Vector3d::Zero()));
  EXPECT_FALSE(y_down.contradicts(kRoad, Eigen::Vector3d(0, 1, 0), Eigen::Vector3d::Zero()));
  const FacingCheck off;
  EXPECT_FALSE(off.enabled());
  EXPECT_FALSE(off.contradicts(kRoad, Eigen::Vector3d(0, 0, 9), Eigen::Vector3d::Zero()));
}

TEST(SemanticTsdf, ARoadLabelAboveTheSensorIsDroppedAndCounted) {
  const std::int64_t above = pointsAbove(wallScan(kRoad, 1, 1));
  const Fused on = fuseWallLabelled(kRoad, "{voxel_size: 0.1}");
  EXPECT_EQ(on.upper, kNoLabel);
  EXPECT_EQ(on.lower, kRoad);
  EXPECT_EQ(on.dropped, above);
  const Fused ceiling = fuseWallLabelled(kCeiling, "{voxel_size: 0.1}");
  EXPECT_EQ(ceiling.upper, kCeiling);
  EXPECT_EQ(ceiling.lower, kNoLabel);
  for (const std::uint16_t any : {kWall, kFloor}) {
    const Fused f = fuseWallLabelled(any, "{voxel_size: 0.1}");
    EXPECT_EQ(f.upper, any);
    EXPECT_EQ(f.lower, any);
    EXPECT_EQ(f.dropped, 0);
  }
  const Fused off = fuseWallLabelled(kRoad, "{voxel_size: 0.1, facing_check: false}");
  EXPECT_EQ(off.upper, kRoad);
  EXPECT_EQ(off.lower, kRoad);
  EXPECT_EQ(off.dropped, 0);
  const Fused flipped = fuseWallLabelled(kRoad, "{voxel_size: 0.1, world_up: [0, 0, -1]}");
  EXPECT_EQ(flipped.upper, kRoad);
  EXPECT_EQ(flipped.lower, kNoLabel);
}

TEST(SemanticTsdf, TheReferenceIntegrationDropsTheSameLabels) {
  const Fused reference = fuseWallLabelled(kCeiling, "{voxel_size: 0.1, strategy: reference}");
  EXPECT_EQ(reference.upper, kCeiling);
  EXPECT_EQ(reference.lower, kNoLabel);
}

TEST(SemanticTsdf, AZeroUpVectorIsRefusedByName) {
  try {
    makeTsdf("{voxel_size: 0.1, world_up: [0, 0, 0]}");
    FAIL() << "a zero world_up was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("world_up"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(makeTsdf("{voxel_size: 0.1, world_up: [0, 0, 0], facing_check: false}"));  // not read when off
}
