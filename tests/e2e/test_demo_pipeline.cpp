// End to end: the shipped demo pipeline, run by the semesh command on a simulated
// recording, with some masks missing (those frames go on geometry-only, counted).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "semesh/trajectory.hpp"
#include "sim_recording.hpp"

using namespace semesh;
using namespace semesh::test;
namespace fs = boost::filesystem;

TEST(DemoPipeline, RunsOnASimulatedRecordingAndReportsEverything) {
  const auto& rec = smallRecording();
  TempDir d;
  // A copy of the masks with three of them removed.
  fs::create_directories(d.file("masks/cam0"));
  int copied = 0, removed = 0;
  for (fs::directory_iterator it(rec.file("masks/cam0")), end; it != end; ++it) {
    const bool drop = it->path().extension() == ".png" && removed < 3 && ++copied % 5 == 0;
    if (drop) {
      ++removed;
      continue;
    }
    fs::copy_file(it->path(), d.file("masks/cam0/" + it->path().filename().string()));
  }
  fs::copy_file(rec.file("masks/categories.json"), d.file("masks/categories.json"));
  ASSERT_EQ(removed, 3);
  const std::string cmd = std::string("'") + SEMESH_CLI + "' run '" + SEMESH_SOURCE_DIR + "/configs/demo.yaml' --out " + d.file("out") +
                          " --set source.path=" + rec.file("recording.bag") +
                          " --set 'source.topics={lidar: /os_cloud_node/points, imu: /imu/data, cameras: [/cam0/image_raw]}'" +
                          " --set masks.path=" + d.file("masks") + " --set odometry.plugin=trajectory_file --set odometry.path=" + rec.file("gt_trajectory.tum") +
                          " --set calibration.camchain=" + rec.file("camchain.yaml") +
                          " --set calibration.lidar_imu=" + rec.file("lidar_imu.yaml");
  const auto r = runCommand(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto report = nlohmann::json::parse(readFile(d.file("out/report.json")));
  EXPECT_EQ(report["scans"], 20);
  EXPECT_EQ(report["counters"]["masks.frames_without_mask"], 3);
  EXPECT_GT(report["counters"]["source.points_dropped_zero_range"].get<int>(), 0);
  EXPECT_NEAR(report["recording_seconds"].get<double>(), 2.0, 0.01);
  EXPECT_GT(report["real_time_factor"].get<double>(), 0.0);
  EXPECT_EQ(report["stages"]["masks"]["plugin"], "coco_panoptic");
  // The written trajectory is the ground truth at each scan's end.
  const auto est = readTumTrajectory(d.file("out/trajectory.tum"));
  const PoseTrack gt(readTumTrajectory(rec.file("gt_trajectory.tum")));
  ASSERT_EQ(est.size(), 20u);
  for (const auto& p : est) {
    const auto g = gt.at(p.stamp);
    ASSERT_TRUE(g.has_value());
    EXPECT_LT((g->translation() - p.T_W_I.translation()).norm(), 1e-6);
  }
}

TEST(DemoPipeline, ShippedPipelineWithLioAndLabelTransferOnASimulatedRecording) {
  // The demo as shipped (lio, three filters, direct projection), on the small recording.
  const auto& rec = smallRecording();
  TempDir d;
  const std::string cmd = std::string("'") + SEMESH_CLI + "' run '" + SEMESH_SOURCE_DIR + "/configs/demo.yaml' --quiet --out " + d.file("out") +
                          " --set source.path=" + rec.file("recording.bag") +
                          " --set 'source.topics={lidar: /os_cloud_node/points, imu: /imu/data, cameras: [/cam0/image_raw]}'" +
                          " --set masks.path=" + rec.file("masks") + " --set calibration.camchain=" + rec.file("camchain.yaml") +
                          " --set calibration.lidar_imu=" + rec.file("lidar_imu.yaml");
  const auto r = runCommand(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto report = nlohmann::json::parse(readFile(d.file("out/report.json")));
  EXPECT_GE(report["scans"].get<int>(), 8);  // the first second initialises the filter
  EXPECT_GT(report["counters"]["transfer.points_labelled"].get<long long>(), 10000);
  const auto labels = runCommand(std::string("'") + SEMESH_CLI + "' eval labels --labelled " + d.file("out/labelled") + " --gt " +
                                 rec.file("gt_labels") + " --json " + d.file("labels.json"));
  ASSERT_EQ(labels.exit_code, 0) << labels.output;
  const auto m = nlohmann::json::parse(readFile(d.file("labels.json")));
  EXPECT_GT(m["precision"].get<double>(), 0.95) << labels.output;
  EXPECT_GT(m["coverage"].get<double>(), 0.6) << labels.output;
  const auto traj = runCommand(std::string("'") + SEMESH_CLI + "' eval traj --est " + d.file("out/trajectory.tum") + " --gt " +
                               rec.file("gt_trajectory.tum") + " --json " + d.file("traj.json"));
  ASSERT_EQ(traj.exit_code, 0) << traj.output;
  EXPECT_LT(nlohmann::json::parse(readFile(d.file("traj.json")))["ate_rmse_m"].get<double>(), 0.05) << traj.output;
}
