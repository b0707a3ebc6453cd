// The label-aware TSDF: fusion rules against hand-computed values (eqs. 2-4) and a plane
// seen head-on.
#include <gtest/gtest.h>

#include "../../plugins/semantic_tsdf/fusion_rules.hpp"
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

TEST(SemanticTsdf, PlaneSeenHeadOnGivesItsSignedDistance) {
  // A wall at x = 3 m seen from the origin; semantics off (the baseline).
  auto tsdf = test::makeStage<Integrator>(StageKind::Integrator, "semantic_tsdf", "{semantics: false, voxel_size: 0.1}");
  RunReport report;
  tsdf->start(report);
  LabelledCloud pts;
  for (int i = -20; i <= 20; ++i)
    for (int j = -20; j <= 20; ++j) {
      LabelledPoint p;
      p.x = 3.0f;
      p.y = 0.02f * i;
      p.z = 0.02f * j;
      p.label = kNoLabel;
      pts.push_back(p);
    }
  SemanticMap map(tsdf->voxelSize());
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
