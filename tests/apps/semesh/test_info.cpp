// semesh info on a simulated recording: the topics, counts, rates, point fields and
// images it reports are the simulator's, and --pipeline says what a pipeline reads.
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sim_recording.hpp"
#include "test_support.hpp"

using semesh::test::runCommand;
using semesh::test::TempDir;
using semesh::test::writeFile;

namespace {

std::string cli(const std::string& args) { return std::string("'") + SEMESH_CLI + "' " + args; }

const nlohmann::json* topic(const nlohmann::json& info, const std::string& name) {
  for (const auto& t : info["topics"])
    if (t["name"] == name) return &t;
  return nullptr;
}

}  // namespace

TEST(Cli, InfoListsWhatTheRecordingHolds) {
  const auto& rec = semesh::test::smallRecording();
  TempDir d;
  const auto r = runCommand(cli("info " + rec.file("recording.bag") + " --json " + d.file("info.json")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("/os_cloud_node/points  sensor_msgs/PointCloud2  20 messages, 10.0 Hz"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("512 x 16 points"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("per-point time: t (ns since stamp); ring: ring"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("/imu/data  sensor_msgs/Imu  401 messages, 200.0 Hz"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("320 x 240, rgb8"), std::string::npos) << r.output;
  std::ifstream in(d.file("info.json"));
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_EQ(j["topics"].size(), 3u);
  const nlohmann::json* lidar = topic(j, "/os_cloud_node/points");
  ASSERT_TRUE(lidar);
  EXPECT_EQ((*lidar)["messages"], 20);
  EXPECT_NEAR((*lidar)["rate_hz"].get<double>(), 10.0, 1e-6);
  EXPECT_EQ((*lidar)["cloud"]["ring"], "ring");
  EXPECT_NEAR(j["end_s"].get<double>() - j["begin_s"].get<double>(), 2.0, 0.01);
  const nlohmann::json* imu = topic(j, "/imu/data");
  ASSERT_TRUE(imu);
  EXPECT_NEAR((*imu)["rate_hz"].get<double>(), 200.0, 1e-6);
}

TEST(Cli, InfoSaysWhatAPipelineWillRead) {
  const auto& rec = semesh::test::smallRecording();
  TempDir d;
  // A trajectory file holding the first half of the ground truth: half the scans have poses.
  std::ifstream gt(rec.file("gt_trajectory.tum"));
  std::ofstream half(d.file("half.tum"));
  std::size_t lines = 0;
  for (std::string line; std::getline(gt, line);)
    if (!line.empty() && line[0] != '#' && lines++ < 200) half << line << "\n";
  half.close();
  std::string pipeline = semesh::test::groundTruthPoseMeshPipeline(rec);
  pipeline.replace(pipeline.find(rec.file("gt_trajectory.tum")), rec.file("gt_trajectory.tum").size(), d.file("half.tum"));
  pipeline.replace(pipeline.find("cameras: []"), 11, "cameras: [/cam0/image_raw, /cam9/image_raw]");
  writeFile(d.file("p.yaml"), pipeline);
  const auto r = runCommand(cli("info " + rec.file("recording.bag") + " --pipeline " + d.file("p.yaml") + " --json " + d.file("i.json")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("lidar /os_cloud_node/points: 20 messages"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("camera /cam9/image_raw: NOT IN THE BAG"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("camera /cam0/image_raw: calibrated as cam0"), std::string::npos) << r.output;
  std::ifstream in(d.file("i.json"));
  const nlohmann::json j = nlohmann::json::parse(in)["pipeline"];
  // 200 IMU-rate poses span 0.995 s: the scans at 0.0-0.9 s (the simulator stamps scans at
  // their start, every 0.1 s).
  EXPECT_EQ(j["trajectory"]["scans"], 20);
  EXPECT_EQ(j["trajectory"]["scans_covered"], 10);
  EXPECT_EQ(j["trajectory"]["poses"], 200);
}

TEST(Cli, InfoOnSomethingThatIsNoBagNamesTheFile) {
  TempDir d;
  writeFile(d.file("not_a.bag"), "hello\n");
  const auto r = runCommand(cli("info " + d.file("not_a.bag")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(d.file("not_a.bag")), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("cannot open the bag"), std::string::npos) << r.output;
  const auto missing = runCommand(cli("info " + d.file("missing.bag")));
  EXPECT_EQ(missing.exit_code, 1) << missing.output;
  EXPECT_NE(missing.output.find("no such file"), std::string::npos) << missing.output;
}
