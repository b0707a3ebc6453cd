// lidar_odometry on a simulated 32-beam walk (no IMU used) against exact ground truth,
// its pose(t) between and just after scans, and its answers to scans it cannot use.
#include <gtest/gtest.h>

#include "semesh/eval/trajectory_metrics.hpp"
#include "semesh/util/trajectory.hpp"
#include "sim_recording.hpp"
#include "stage_factory.hpp"

using namespace semesh;
using namespace semesh::test;

namespace {

/// 12 s of a 32 x 1024 walk at 1.2 m/s with the simulator's gait (bob, pitch, head turns),
/// on a seed no parameter was tuned on.
const SimRecording& walk32() {
  static TempDir dir;
  static SimRecording rec = [] {
    SimRecording r;
    r.dir = dir.file("walk32");
    r.options = smallSimOptions(r.dir);
    r.options.seed = 17;
    r.options.duration_s = 12.0;
    r.options.cameras = 0;
    r.options.gt_points_per_m2 = 0;
    r.options.lidar.beams = 32;
    r.options.lidar.columns = 1024;
    r.options.trajectory.speed = 1.2;
    sim::runSimulation(r.options);
    return r;
  }();
  return rec;
}

struct OdometryRun {
  std::vector<StampedPose> poses;
  std::vector<LidarCloud::Ptr> deskewed;
  RunReport report;
};

/// Every scan of the recording through the odometry, in order, as the pipeline feeds it.
void runOdometry(const SimRecording& rec, OdometryRun& run, const std::string& params = "", std::unique_ptr<Odometry>* keep = nullptr) {
  const Calibration calib = loadCalibration("", rec.file("lidar_imu.yaml"));
  auto src = makeStage<DataSource>(StageKind::DataSource, "rosbag",
                                   "{path: " + rec.file("recording.bag") + ", topics: {lidar: /os_cloud_node/points}, lidar_only: true}", calib);
  auto odo = makeStage<Odometry>(StageKind::Odometry, "lidar_odometry", params, calib);
  src->start(run.report);
  odo->start(run.report);
  SensorEvent e;
  while (src->next(e))
    if (auto* s = std::get_if<LidarScan>(&e)) {
      OdometryOutput out;
      if (odo->processScan(*s, out)) {
        run.poses.push_back({out.stamp, out.T_W_I});
        run.deskewed.push_back(out.deskewed);
      }
    }
  odo->finish();
  if (keep) *keep = std::move(odo);
}

}  // namespace

TEST(LidarOdometry, TracksAHandHeldWalkWithoutTheImu) {
  const auto& rec = walk32();
  OdometryRun run;
  runOdometry(rec, run);
  ASSERT_EQ(run.poses.size(), 120u);  // every scan gets a pose, the first included
  EXPECT_EQ(run.report.counter("odometry.scans_unregistered"), 0);
  const auto m = eval::evaluateTrajectory(run.poses, readTumTrajectory(rec.file("gt_trajectory.tum")), eval::TrajectoryEvalOptions{});
  // 3.0 cm on this 12 s walk, most of it from the first half second (the first scans are
  // registered before any motion is known); docs/benchmarks.md has the 60 s walks.
  EXPECT_LT(m.ate_rmse, 0.04) << m.toText();
  EXPECT_LT(m.drift_percent, 0.5) << m.toText();
  // The gate adapted from its 2 m start to what the predictions actually missed by.
  EXPECT_GT(run.report.toJson()["lidar_odometry"]["threshold_samples"].get<int>(), 100);
}

TEST(LidarOdometry, PoseAtInterpolatesBetweenScansAndExtrapolatesOnlyALittle) {
  const auto& rec = walk32();
  std::unique_ptr<Odometry> odo;
  OdometryRun run;
  runOdometry(rec, run, "{max_extrapolation: 0.05}", &odo);
  ASSERT_GT(run.poses.size(), 10u);
  // At a scan end: that scan's pose.
  const StampedPose& a = run.poses[run.poses.size() - 3];
  const StampedPose& b = run.poses[run.poses.size() - 2];
  const auto at_a = odo->poseAt(a.stamp);
  ASSERT_TRUE(at_a);
  EXPECT_LT((at_a->translation() - a.T_W_I.translation()).norm(), 1e-9);
  // Half-way: half-way.
  const auto mid = odo->poseAt((a.stamp + b.stamp) / 2);
  ASSERT_TRUE(mid);
  EXPECT_LT((mid->translation() - 0.5 * (a.T_W_I.translation() + b.T_W_I.translation())).norm(), 1e-6);
  // Just after the last scan: extrapolated along the motion; far after, or before the
  // kept history: no pose rather than a guess.
  const StampedPose& last = run.poses.back();
  const auto ahead = odo->poseAt(last.stamp + 30000000);
  ASSERT_TRUE(ahead);
  const Eigen::Vector3d step = last.T_W_I.translation() - b.T_W_I.translation();
  EXPECT_GT((ahead->translation() - last.T_W_I.translation()).dot(step), 0.0);
  EXPECT_FALSE(odo->poseAt(last.stamp + 100000000));
  EXPECT_FALSE(odo->poseAt(run.poses.front().stamp - 1));
}

TEST(LidarOdometry, ScansItCannotUseAreSkippedOrCarriedAndCounted) {
  const Calibration calib = loadCalibration("", walk32().file("lidar_imu.yaml"));
  auto odo = makeStage<Odometry>(StageKind::Odometry, "lidar_odometry", "", calib);
  RunReport report;
  odo->start(report);
  EXPECT_FALSE(odo->needsImu());
  OdometryOutput out;
  LidarScan empty;
  empty.stamp = kNsPerSecond;
  EXPECT_FALSE(odo->processScan(empty, out));  // nothing to register, no pose
  // Three points: the first fixes the world, the next cannot be registered on so little
  // and is carried by the motion model, and says so.
  auto few = [](Timestamp stamp) {
    LidarScan s;
    s.stamp = stamp;
    for (int i = 0; i < 3; ++i) {
      LidarPoint p;
      p.x = 2.0f + static_cast<float>(i);
      p.y = 1.0f;
      p.z = 0.5f;
      p.t_ns = 1000 * i;
      s.cloud->push_back(p);
    }
    return s;
  };
  ASSERT_TRUE(odo->processScan(few(2 * kNsPerSecond), out));
  ASSERT_TRUE(odo->processScan(few(2 * kNsPerSecond + 100000000), out));
  EXPECT_TRUE(out.T_W_I.matrix().allFinite());
  EXPECT_EQ(report.counter("odometry.scans_unregistered"), 1);
  // A scan older than the last one: no pose.
  EXPECT_FALSE(odo->processScan(few(kNsPerSecond), out));
}

TEST(LidarOdometry, PclGicpRegistrationRunsTheSameWalk) {
  // The second registration, for comparing on one's own data: on the first 3 s it tracks
  // the walk (its accuracy and cost on the 60 s walks are in docs/benchmarks.md).
  static TempDir dir;
  SimRecording rec;
  rec.dir = dir.file("short");
  rec.options = walk32().options;
  rec.options.out_dir = rec.dir;
  rec.options.duration_s = 3.0;
  sim::runSimulation(rec.options);
  OdometryRun run;
  runOdometry(rec, run, "{registration: gicp}");
  ASSERT_EQ(run.poses.size(), 30u);
  const auto m = eval::evaluateTrajectory(run.poses, readTumTrajectory(rec.file("gt_trajectory.tum")), eval::TrajectoryEvalOptions{});
  EXPECT_LT(m.ate_rmse, 0.2) << m.toText();
  EXPECT_LT(m.drift_percent, 5.0) << m.toText();
  EXPECT_EQ(run.report.toJson()["lidar_odometry"]["registration"], "gicp");
}
