// The lio odometry on simulated recordings with exact ground truth, and on constructed
// bad input.
#include <deque>

#include <gtest/gtest.h>

#include "semesh/util/deskew.hpp"
#include "semesh/util/trajectory.hpp"
#include "sim_recording.hpp"
#include "stage_factory.hpp"
#include "semesh/eval/trajectory_metrics.hpp"

using namespace semesh;
using namespace semesh::test;

namespace {

/// 6 s of the hall, 16 x 512 LiDAR, no cameras: enough for the filter to settle.
const SimRecording& walkRecording() {
  static TempDir dir;
  static SimRecording rec = [] {
    SimRecording r;
    r.dir = dir.file("walk");
    r.options = smallSimOptions(r.dir);
    r.options.duration_s = 6.0;
    r.options.cameras = 0;
    r.options.seed = 5;
    sim::runSimulation(r.options);
    return r;
  }();
  return rec;
}

/// A scan of one point 1 m ahead at the scan's stamp (a plain point type: every field the
/// odometry reads is set).
LidarScan onePointScan() {
  LidarScan scan;
  LidarPoint p;
  p.x = 1;
  p.y = p.z = 0;
  p.t_ns = 0;
  scan.cloud->push_back(p);
  return scan;
}

struct LioRun {
  std::vector<StampedPose> scan_poses;
  std::vector<StampedPose> queried;  ///< poseAt() at times between scans (camera-like stamps)
  std::vector<std::size_t> queried_scan;  ///< the scan each query was made after
  RunReport report;
  std::vector<LidarCloud::Ptr> deskewed;
  std::vector<Timestamp> scan_stamps;
};

/// Feeds a recording to lio as the pipeline does: IMU at once, each scan once the IMU
/// has passed its end by 20 ms; queries pose(t) 30 and 70 ms before each scan end.
void runLio(const SimRecording& rec, LioRun& run, const std::string& params = "") {
  const Calibration calib = loadCalibration("", rec.file("lidar_imu.yaml"));
  auto src = makeStage<DataSource>(StageKind::DataSource, "rosbag", "{path: " + rec.file("recording.bag") + ", lidar_only: false}", calib);
  auto lio = makeStage<Odometry>(StageKind::Odometry, "lio", params, calib);
  src->start(run.report);
  lio->start(run.report);
  std::deque<LidarScan> pending;
  auto flush = [&](Timestamp now, bool all) {
    while (!pending.empty()) {
      std::int32_t hi = 0;
      for (const auto& p : pending.front().cloud->points) hi = std::max(hi, p.t_ns);
      if (!all && now < pending.front().stamp + hi + 20000000) break;
      OdometryOutput out;
      if (lio->processScan(pending.front(), out)) {
        run.scan_poses.push_back({out.stamp, out.T_W_I});
        run.deskewed.push_back(out.deskewed);
        run.scan_stamps.push_back(pending.front().stamp);
        for (Timestamp dt : {30000000LL, 70000000LL})
          if (const auto q = lio->poseAt(out.stamp - dt)) {
            run.queried.push_back({out.stamp - dt, *q});
            run.queried_scan.push_back(run.scan_poses.size() - 1);
          }
      }
      pending.pop_front();
    }
  };
  SensorEvent e;
  while (src->next(e)) {
    if (const auto* imu = std::get_if<ImuSample>(&e)) {
      lio->addImu(*imu);
      flush(imu->stamp, false);
    } else if (auto* s = std::get_if<LidarScan>(&e)) {
      pending.push_back(std::move(*s));
    }
  }
  flush(0, true);
  lio->finish();
}

}  // namespace

TEST(Lio, ConvergesFromAMovingStartAndTracksTheGroundTruth) {
  const auto& rec = walkRecording();
  LioRun run;
  runLio(rec, run);
  ASSERT_GT(run.scan_poses.size(), 40u);
  EXPECT_EQ(run.report.counter("odometry.scans_imu_only"), 0);
  const auto gt = readTumTrajectory(rec.file("gt_trajectory.tum"));
  const auto m = eval::evaluateTrajectory(run.scan_poses, gt, eval::TrajectoryEvalOptions{});
  EXPECT_LT(m.ate_rmse, 0.03) << m.toText();
  // Settled: over the last 2 s every scan is within 2 cm of the truth (after alignment).
  const PoseTrack truth(gt);
  for (const auto& p : run.scan_poses) {
    if (p.stamp < run.scan_poses.back().stamp - 2 * kNsPerSecond) continue;
    const Eigen::Vector3d a = m.alignment * p.T_W_I.translation();
    EXPECT_LT((a - truth.at(p.stamp)->translation()).norm(), 0.02) << toSeconds(p.stamp);
  }
}

TEST(Lio, PoseAtCameraStampsMatchesGroundTruth) {
  // What the label transfer needs from pose(t) is the motion between a scan's end and a
  // camera stamp near it (eq. 1): compare that relative pose with the ground truth's, so
  // that the (in a short, straight walk ill-conditioned) world alignment does not enter.
  const auto& rec = walkRecording();
  LioRun run;
  runLio(rec, run);
  const PoseTrack truth(readTumTrajectory(rec.file("gt_trajectory.tum")));
  std::size_t checked = 0;
  for (std::size_t i = 0; i < run.queried.size(); ++i) {
    const StampedPose& scan = run.scan_poses[run.queried_scan[i]];
    if (scan.stamp < run.scan_poses.front().stamp + 2 * kNsPerSecond) continue;  // let it settle
    const Eigen::Isometry3d est = scan.T_W_I.inverse() * run.queried[i].T_W_I;
    const Eigen::Isometry3d gt = truth.at(scan.stamp)->inverse() * *truth.at(run.queried[i].stamp);
    EXPECT_LT((est.translation() - gt.translation()).norm(), 0.01) << toSeconds(run.queried[i].stamp);
    EXPECT_LT(Eigen::AngleAxisd(est.linear().transpose() * gt.linear()).angle() * 180 / M_PI, 0.1) << toSeconds(run.queried[i].stamp);
    ++checked;
  }
  EXPECT_GT(checked, 40u);
}

TEST(Lio, DeskewReproducesTheUndistortedSweep) {
  // Exact poses (trajectory_file on the ground truth) must move every point to where the
  // sensor at the scan end sees it; lio's own deskew must come close to that.
  const auto& rec = walkRecording();
  const Calibration calib = loadCalibration("", rec.file("lidar_imu.yaml"));
  auto exact = makeStage<Odometry>(StageKind::Odometry, "trajectory_file", "{path: " + rec.file("gt_trajectory.tum") + "}", calib);
  const sim::SimWorld world(rec.options);
  const sim::Scene& scene = world.scene;
  const sim::Trajectory& traj = world.trajectory;
  const sim::RayCaster& caster = world.caster;
  const sim::LidarSim lidar(rec.options.lidar, sim::simLidarExtrinsic());
  const sim::SimulatedScan s = lidar.scan(caster, scene, traj, 3.0, rec.options.epoch, rec.options.seed, 30);
  LidarScan scan;
  scan.stamp = s.stamp;
  std::vector<Eigen::Vector3d> truth_W;
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    if (s.points[i].isZero()) continue;
    LidarPoint p;
    p.x = s.points[i].x();
    p.y = s.points[i].y();
    p.z = s.points[i].z();
    p.t_ns = static_cast<std::int32_t>(s.t_ns[i]);
    scan.cloud->push_back(p);
    // Where the noise-free return really is, in the world.
    const double t = toSeconds(s.stamp - rec.options.epoch) + s.t_ns[i] * 1e-9;
    truth_W.push_back(traj.at(t).T_W_I * sim::simLidarExtrinsic() * (s.points[i].normalized().cast<double>() * s.truth[i].range));
  }
  OdometryOutput out;
  ASSERT_TRUE(exact->processScan(scan, out));
  const Eigen::Isometry3d T_W_Lend = out.T_W_I * sim::simLidarExtrinsic();
  double worst = 0, raw_mean = 0;
  for (std::size_t i = 0; i < truth_W.size(); ++i) {
    const Eigen::Vector3d d = T_W_Lend * (*out.deskewed)[i].getVector3fMap().cast<double>();
    worst = std::max(worst, (d - truth_W[i]).norm());
    raw_mean += (T_W_Lend * (*scan.cloud)[i].getVector3fMap().cast<double>() - truth_W[i]).norm();
  }
  raw_mean /= truth_W.size();
  EXPECT_LT(worst, 5 * rec.options.lidar.range_noise + 2e-3);  // within noise
  EXPECT_GT(raw_mean, 0.02);  // without deskew the sweep is visibly distorted
}

TEST(Lio, DegenerateGeometryKeepsPropagatingAndSaysSo) {
  // A still platform facing a single wall: position along the wall is unobservable.
  auto lio = makeStage<Odometry>(StageKind::Odometry, "lio", "{init_time: 0.5}");
  RunReport report;
  lio->start(report);
  const Timestamp t0 = 100 * kNsPerSecond;
  int registered = 0;
  Eigen::Vector3d last = Eigen::Vector3d::Zero();
  auto feedImu = [&](int chunk) {  // 100 ms of a still IMU at 200 Hz
    for (int i = 0; i < 20; ++i) {
      ImuSample imu;
      imu.stamp = t0 + (chunk * 20 + i) * 5000000LL;
      imu.accel = Eigen::Vector3d(0, 0, 9.81);
      lio->addImu(imu);
    }
  };
  feedImu(0);
  for (int k = 0; k < 30; ++k) {
    feedImu(k + 1);  // as in the pipeline, IMU past the scan's end has arrived
    LidarScan scan;
    scan.stamp = t0 + k * 100000000LL;
    for (int a = 0; a < 60; ++a)
      for (int b = 0; b < 30; ++b) {
        LidarPoint p;
        p.x = 4.0f;
        p.y = -3.0f + 0.1f * a;
        p.z = -1.5f + 0.1f * b;
        p.t_ns = static_cast<std::int32_t>(99000000LL * (a * 30 + b) / 1800);
        scan.cloud->push_back(p);
      }
    OdometryOutput out;
    if (lio->processScan(scan, out)) {
      ++registered;
      last = out.T_W_I.translation();
    }
  }
  EXPECT_GT(registered, 20);
  EXPECT_GT(report.counter("odometry.degenerate_scans"), 0);
  EXPECT_LT(last.norm(), 0.1);  // no divergence
}

TEST(Lio, BadImuInputIsCountedOrNamed) {
  auto lio = makeStage<Odometry>(StageKind::Odometry, "lio", "{init_time: 0.2}");
  RunReport report;
  lio->start(report);
  ImuSample a, b, c;
  a.stamp = kNsPerSecond;
  b.stamp = a.stamp + 200000000;  // a 200 ms gap
  b.gyro = Eigen::Vector3d(50, 0, 0);  // beyond the saturation limit
  c.stamp = b.stamp + 5000000;
  lio->addImu(a);
  lio->addImu(b);
  lio->addImu(c);
  EXPECT_EQ(report.counter("odometry.imu_gaps"), 1);
  EXPECT_EQ(report.counter("odometry.imu_saturated"), 1);
  auto none = makeStage<Odometry>(StageKind::Odometry, "lio", "{init_time: 0.2}");
  none->start(report);
  LidarScan scan = onePointScan();
  OdometryOutput out;
  try {
    for (int k = 0; k < 20; ++k) {
      scan.stamp = kNsPerSecond + k * 100000000LL;
      none->processScan(scan, out);
    }
    FAIL() << "no error without IMU";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("no IMU samples arrived"), std::string::npos) << e.what();
  }
}

TEST(Lio, ScansFarOutsideTheImuSpanAreSkippedAndNamed) {
  // A scan stamped 1000 s off used to be placed by extrapolating the filter for 997 s.
  auto lio = makeStage<Odometry>(StageKind::Odometry, "lio", "{init_time: 0.2}");
  RunReport report;
  lio->start(report);
  for (int k = 0; k <= 400; ++k) {  // 2 s of a still IMU at 200 Hz, from t = 1 s
    ImuSample s;
    s.stamp = kNsPerSecond + k * 5000000LL;
    s.accel = Eigen::Vector3d(0, 0, 9.81);
    lio->addImu(s);
  }
  LidarScan scan = onePointScan();
  OdometryOutput out;
  auto at = [&](double seconds) {
    scan.stamp = fromSeconds(seconds);
    return lio->processScan(scan, out);
  };
  EXPECT_FALSE(at(1.5));  // initialises (the first 0.2 s of IMU data); fixes the start state
  EXPECT_EQ(report.counter("odometry.scans_during_initialization"), 1);
  EXPECT_TRUE(at(1.6));
  EXPECT_FALSE(at(1000.0));  // far after the last sample (3 s)
  EXPECT_EQ(report.counter("odometry.scans_outside_imu_span"), 1);
  const std::string warnings = report.toJson()["warnings"].dump();
  EXPECT_NE(warnings.find("the scan stamped 1000.000000 s lies 997.000000 s outside the IMU samples"), std::string::npos) << warnings;
  EXPECT_TRUE(at(2.0));        // the run goes on
  EXPECT_TRUE(at(3.3));        // 0.3 s past the last sample: within max_extrapolation
  EXPECT_FALSE(at(3.9));
  EXPECT_EQ(report.counter("odometry.scans_outside_imu_span"), 2);
}

TEST(TrajectoryFile, ScansOutsideTheFileAreSkippedCountedAndNamed) {
  const SimRecording& rec = walkRecording();
  auto odo = makeStage<Odometry>(StageKind::Odometry, "trajectory_file", "{path: " + rec.file("gt_trajectory.tum") + "}");
  RunReport report;
  odo->start(report);
  LidarScan scan = onePointScan();
  scan.stamp = fromSeconds(5000.0);
  OdometryOutput out;
  EXPECT_FALSE(odo->processScan(scan, out));
  EXPECT_EQ(report.counter("odometry.scans_outside_trajectory"), 1);
  const std::string warnings = report.toJson()["warnings"].dump();
  EXPECT_NE(warnings.find("the scan ending 5000.000000 s lies outside the trajectory file's time span"), std::string::npos) << warnings;
}
