// `semesh eval traj` metrics on cases with hand-computable answers.
#include <cmath>
#include <cstdint>
#include <functional>

#include <gtest/gtest.h>

#include "semesh/errors.hpp"
#include "semesh/eval/trajectory_metrics.hpp"
#include "semesh/util/trajectory.hpp"
#include "test_support.hpp"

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

namespace {

double degreesBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180.0 / M_PI;
}

/// `truth` seen from a world frame `T_gt_est` away, each pose a few mm and a few hundredths
/// of a degree off (a fixed pseudo-random sequence), as an odometry's estimate would be.
std::vector<StampedPose> estimateOf(const std::vector<StampedPose>& truth, const Eigen::Isometry3d& T_gt_est) {
  std::vector<StampedPose> est = truth;
  std::uint32_t x = 7;
  const auto noise = [&] { return (x = x * 1664525u + 1013904223u) / 4294967296.0 - 0.5; };  // [-0.5, 0.5)
  for (auto& p : est) {
    Eigen::Isometry3d wobble = Eigen::Isometry3d::Identity();
    wobble.translation() = 0.01 * Eigen::Vector3d(noise(), noise(), noise());
    wobble.linear() = Eigen::AngleAxisd(0.04 * M_PI / 180 * noise(), Eigen::Vector3d(noise(), noise(), noise()).normalized()).toRotationMatrix();
    p.T_W_I = T_gt_est.inverse() * p.T_W_I * wobble;
  }
  return est;
}

}  // namespace

TEST(TrajectoryEval, PosesAlignmentFixesTheRollThatAStraightPathLeavesFree) {
  // 20 m down a hall, 2 mm of sideways sway: the positions cannot tell the rotation about
  // the line, the orientations can.
  std::vector<StampedPose> hall;
  for (int i = 0; i <= 200; ++i) {
    StampedPose p;
    p.stamp = kNsPerSecond + i * 100000000LL;
    p.T_W_I.translation() = Eigen::Vector3d(0.1 * i, 0.002 * std::sin(0.3 * i), 1.2);
    p.T_W_I.linear() = Eigen::AngleAxisd(0.05 * std::sin(0.05 * i), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    hall.push_back(p);
  }
  Eigen::Isometry3d T_gt_est = Eigen::Isometry3d::Identity();
  T_gt_est.linear() = (Eigen::AngleAxisd(1.3, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitX())).toRotationMatrix();
  T_gt_est.translation() = Eigen::Vector3d(4, -7, -1.5);
  const auto est = estimateOf(hall, T_gt_est);

  TrajectoryEvalOptions o;
  const auto by_positions = evaluateTrajectory(est, hall, o);
  o.align = Alignment::Poses;
  const auto by_poses = evaluateTrajectory(est, hall, o);
  // Both fit the positions (the ATE hardly differs); only the poses' alignment has the
  // estimate's world the right way up.
  EXPECT_LT(by_positions.ate_rmse, 0.01);
  EXPECT_LT(by_poses.ate_rmse, by_positions.ate_rmse + 0.001);
  EXPECT_GT(degreesBetween(by_positions.alignment.linear(), T_gt_est.linear()), 0.1);
  EXPECT_LT(degreesBetween(by_poses.alignment.linear(), T_gt_est.linear()), 0.01);
  EXPECT_LT((by_poses.alignment.translation() - T_gt_est.translation()).norm(), 0.01);
  // The same through alignPoses directly, and the JSON a mesh evaluation reads.
  std::vector<Eigen::Isometry3d> from, to;
  for (std::size_t i = 0; i < est.size(); ++i) from.push_back(est[i].T_W_I), to.push_back(hall[i].T_W_I);
  EXPECT_LT(degreesBetween(alignPoses(from, to).linear(), T_gt_est.linear()), 0.01);
  EXPECT_NEAR(by_poses.toJson()["T_gt_est"][3].get<double>(), by_poses.alignment.translation().x(), 1e-12);
}

TEST(TrajectoryEval, PosesAndPositionsAgreeWhereThePathSpansTheRotation) {
  // A loop that climbs: the positions fix every axis, and both alignments find the frame.
  std::vector<StampedPose> loop;
  for (int i = 0; i <= 300; ++i) {
    StampedPose p;
    const double a = 2 * M_PI * i / 300.0;
    p.stamp = kNsPerSecond + i * 100000000LL;
    p.T_W_I.translation() = Eigen::Vector3d(6 * std::cos(a), 4 * std::sin(a), 0.5 * a);
    p.T_W_I.linear() = Eigen::AngleAxisd(a + M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    loop.push_back(p);
  }
  Eigen::Isometry3d T_gt_est = Eigen::Isometry3d::Identity();
  T_gt_est.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, -2, 3).normalized()).toRotationMatrix();
  T_gt_est.translation() = Eigen::Vector3d(-2, 1, 0.3);
  const auto est = estimateOf(loop, T_gt_est);
  TrajectoryEvalOptions o;
  const auto by_positions = evaluateTrajectory(est, loop, o);
  o.align = Alignment::Poses;
  const auto by_poses = evaluateTrajectory(est, loop, o);
  EXPECT_LT(degreesBetween(by_positions.alignment.linear(), T_gt_est.linear()), 0.02);
  EXPECT_LT(degreesBetween(by_poses.alignment.linear(), T_gt_est.linear()), 0.02);
  EXPECT_LT(degreesBetween(by_poses.alignment.linear(), by_positions.alignment.linear()), 0.02);
  EXPECT_NEAR(by_poses.ate_rmse, by_positions.ate_rmse, 0.0005);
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

namespace {

/// `poses` as KITTI lines (3x4, row-major) and KITTI's times.txt.
void writeKitti(const std::vector<StampedPose>& poses, const std::string& path, const std::string& times) {
  std::ostringstream p, t;
  p.precision(17);
  t.precision(17);
  for (const StampedPose& s : poses) {
    const Eigen::Matrix4d m = s.T_W_I.matrix();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) p << m(r, c) << (r == 2 && c == 3 ? "\n" : " ");
    t << toSeconds(s.stamp) << "\n";
  }
  test::writeFile(path, p.str());
  test::writeFile(times, t.str());
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(TrajectoryFiles, TumAndKittiAreToldApartAndReadAlike) {
  test::TempDir d;
  writeTumTrajectory(d.file("a.tum"), line());
  writeKitti(line(), d.file("a.txt"), d.file("times.txt"));
  EXPECT_EQ(detectTrajectoryFormat(d.file("a.tum")), TrajectoryFormat::Tum);
  EXPECT_EQ(detectTrajectoryFormat(d.file("a.txt")), TrajectoryFormat::Kitti);
  const auto tum = readTrajectory(d.file("a.tum"), TrajectoryFormat::Auto, "", "--gt-times");
  const auto kitti = readTrajectory(d.file("a.txt"), TrajectoryFormat::Auto, d.file("times.txt"), "--gt-times");
  ASSERT_EQ(tum.size(), kitti.size());
  for (std::size_t i = 0; i < tum.size(); ++i) {
    EXPECT_NEAR(toSeconds(tum[i].stamp), toSeconds(kitti[i].stamp), 1e-6);
    EXPECT_LT((tum[i].T_W_I.matrix() - kitti[i].T_W_I.matrix()).cwiseAbs().maxCoeff(), 1e-6);
  }
  // The same trajectory in the two formats: no error at all.
  EXPECT_LT(evaluateTrajectory(kitti, tum, {}).ate_rmse, 1e-6);
}

TEST(TrajectoryFiles, WhatCannotBeReadIsNamed) {
  test::TempDir d;
  writeKitti(line(), d.file("a.txt"), d.file("times.txt"));
  // KITTI poses without their times: the error names the file and the option to set.
  const std::string no_times = errorOf([&] { readTrajectory(d.file("a.txt"), TrajectoryFormat::Auto, "", "--est-times"); });
  EXPECT_NE(no_times.find("a.txt"), std::string::npos) << no_times;
  EXPECT_NE(no_times.find("--est-times"), std::string::npos) << no_times;
  // Neither format: the line and both field counts.
  test::writeFile(d.file("b.txt"), "# stamp x y z\n1.0 2.0 3.0 4.0 5.0 6.0 7.0\n");
  const std::string seven = errorOf([&] { detectTrajectoryFormat(d.file("b.txt")); });
  EXPECT_NE(seven.find("b.txt:2"), std::string::npos) << seven;
  EXPECT_NE(seven.find("7 fields"), std::string::npos) << seven;
  EXPECT_NE(seven.find("KITTI 12"), std::string::npos) << seven;
  // A TUM file read as KITTI by request says KITTI's rule.
  writeTumTrajectory(d.file("a.tum"), line());
  const std::string forced = errorOf([&] { readTrajectory(d.file("a.tum"), TrajectoryFormat::Kitti, d.file("times.txt"), "--gt-times"); });
  EXPECT_NE(forced.find("12 numbers"), std::string::npos) << forced;
}
