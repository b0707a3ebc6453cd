// `semesh eval traj` metrics on cases with hand-computable answers.
#include <gtest/gtest.h>

#include "semesh/errors.hpp"
#include "semesh/eval/trajectory_metrics.hpp"

using namespace semesh;
using namespace semesh::eval;

namespace {

/// A 20 m straight line along x with a gentle yaw, one pose every 0.1 m.
std::vector<StampedPose> line() {
  std::vector<StampedPose> v;
  for (int i = 0; i <= 200; ++i) {
    StampedPose p;
    p.stamp = kNsPerSecond + i * 100000000LL;
    p.T_W_I.translation() = Eigen::Vector3d(0.1 * i, 0.02 * std::sin(0.1 * i), 0.0);
    p.T_W_I.linear() = Eigen::AngleAxisd(0.01 * i, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    v.push_back(p);
  }
  return v;
}

}  // namespace

TEST(TrajectoryEval, RigidOffsetVanishesAfterSe3Alignment) {
  const auto gt = line();
  Eigen::Isometry3d off = Eigen::Isometry3d::Identity();
  off.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, 0.3, 1).normalized()).toRotationMatrix();
  off.translation() = Eigen::Vector3d(3, -2, 1);
  auto est = gt;
  for (auto& p : est) p.T_W_I = off * p.T_W_I;
  TrajectoryEvalOptions o;
  const auto m = evaluateTrajectory(est, gt, o);
  EXPECT_EQ(m.matched, 201u);
  EXPECT_LT(m.ate_rmse, 1e-9);
  EXPECT_NEAR(m.path_length, 20.0, 0.05);
  for (const auto& s : m.rpe) EXPECT_LT(s.trans_rmse_m, 1e-9);
  o.align = Alignment::None;
  auto shifted = gt;
  for (auto& p : shifted) p.T_W_I.translation() += Eigen::Vector3d(0.3, 0.4, 0);
  EXPECT_NEAR(evaluateTrajectory(shifted, gt, o).ate_rmse, 0.5, 1e-9);
  EXPECT_LT(evaluateTrajectory(shifted, gt, o).rpe[0].trans_rmse_m, 1e-9);  // a constant offset has no relative error
}

TEST(TrajectoryEval, Sim3RecoversScale) {
  const auto gt = line();
  auto est = gt;
  for (auto& p : est) p.T_W_I.translation() *= 0.5;
  TrajectoryEvalOptions o;
  o.align = Alignment::Sim3;
  const auto m = evaluateTrajectory(est, gt, o);
  EXPECT_NEAR(m.scale, 2.0, 1e-9);
  EXPECT_LT(m.ate_rmse, 1e-9);
  o.align = Alignment::SE3;
  EXPECT_GT(evaluateTrajectory(est, gt, o).ate_rmse, 1.0);
}

TEST(TrajectoryEval, KnownDriftGivesKnownRelativeError) {
  // The estimate stretches the path by 1 %: over a 10 m segment, 0.1 m of error.
  const auto gt = line();
  auto est = gt;
  for (auto& p : est) p.T_W_I.translation().x() *= 1.01;
  TrajectoryEvalOptions o;
  o.align = Alignment::None;
  const auto m = evaluateTrajectory(est, gt, o);
  for (const auto& s : m.rpe) {
    ASSERT_GT(s.pairs, 0u);
    EXPECT_NEAR(s.trans_mean_percent, 1.0, 0.02) << s.length_m;
  }
  EXPECT_NEAR(m.ate_max, 0.2, 1e-6);
}

TEST(TrajectoryEval, AssociationByTimestampAndClearErrors) {
  const auto gt = line();
  auto est = gt;
  for (auto& p : est) p.stamp += 5000000;  // 5 ms later: within evo's 10 ms
  EXPECT_EQ(evaluateTrajectory(est, gt, TrajectoryEvalOptions{}).matched, 201u);
  for (auto& p : est) p.stamp += 10 * kNsPerSecond * 100;
  EXPECT_THROW(evaluateTrajectory(est, gt, TrajectoryEvalOptions{}), Error);
}
