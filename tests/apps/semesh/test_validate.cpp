// semesh validate on a simulated recording: stages that are each fine but cannot work
// together on what the recording holds are refused before the run.
#include <gtest/gtest.h>

#include "sim_recording.hpp"
#include "test_support.hpp"

using semesh::test::runCommand;
using semesh::test::TempDir;
using semesh::test::writeFile;

namespace {

std::string cli(const std::string& args) { return std::string("'") + SEMESH_CLI + "' " + args; }

}  // namespace

TEST(Cli, ValidateRefusesStagesThatCannotWorkOnTheRecording) {
  const auto& rec = semesh::test::smallRecording();
  TempDir d;
  const std::string calib = "calibration: {camchain: " + rec.file("camchain.yaml") + ", lidar_imu: " + rec.file("lidar_imu.yaml") + "}\n";
  const std::string bag = rec.file("recording.bag");
  // lio on a source told to read no IMU (a LiDAR-only bag): refused, naming the way out.
  writeFile(d.file("no_imu.yaml"), calib + "source: {plugin: rosbag, path: " + bag +
                                       ", lidar_only: true, topics: {lidar: /os_cloud_node/points}}\nodometry: {plugin: lio}\n");
  const auto no_imu = runCommand(cli("validate " + d.file("no_imu.yaml")));
  EXPECT_EQ(no_imu.exit_code, 2) << no_imu.output;
  EXPECT_NE(no_imu.output.find(d.file("no_imu.yaml") + ":3:"), std::string::npos) << no_imu.output;
  EXPECT_NE(no_imu.output.find("odometry 'lio' needs IMU data"), std::string::npos) << no_imu.output;
  // A transfer with masks on a source that reads no camera: refused.
  writeFile(d.file("no_cams.yaml"), semesh::test::groundTruthPoseMeshPipeline(rec) + "masks: {plugin: coco_panoptic, path: " + rec.file("masks") +
                                        "}\ntransfer: {plugin: direct_projection}\n");
  const auto no_cams = runCommand(cli("validate " + d.file("no_cams.yaml")));
  EXPECT_EQ(no_cams.exit_code, 2) << no_cams.output;
  EXPECT_NE(no_cams.output.find("transfer 'direct_projection' labels points from camera frames, and the source reads none"), std::string::npos)
      << no_cams.output;
  // The same recording with its IMU and its camera: ok.
  writeFile(d.file("ok.yaml"), calib + "source: {plugin: rosbag, path: " + bag +
                                   ", topics: {lidar: /os_cloud_node/points, imu: /imu/data, cameras: [/cam0/image_raw]}}\nodometry: {plugin: lio}\n"
                                   "masks: {plugin: coco_panoptic, path: " + rec.file("masks") + "}\ntransfer: {plugin: direct_projection}\n");
  const auto ok = runCommand(cli("validate " + d.file("ok.yaml")));
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
}
