// semesh validate on a simulated recording: stages that are each fine but cannot work
// together on what the recording holds are refused before the run.
#include <filesystem>
#include <fstream>
#include <vector>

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
  EXPECT_NE(no_imu.output.find("{plugin: lidar_odometry}"), std::string::npos) << no_imu.output;
  // The way out named there: the same source with the LiDAR-only odometry is ok.
  writeFile(d.file("lidar_only.yaml"), calib + "source: {plugin: rosbag, path: " + bag +
                                           ", lidar_only: true, topics: {lidar: /os_cloud_node/points}}\nodometry: {plugin: lidar_odometry}\n");
  const auto lidar_only = runCommand(cli("validate " + d.file("lidar_only.yaml")));
  EXPECT_EQ(lidar_only.exit_code, 0) << lidar_only.output;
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

TEST(Cli, EveryShippedConfigurationChecksWithoutItsInputs) {
  namespace fs = std::filesystem;
  const fs::path configs = fs::path(SEMESH_SOURCE_DIR) / "configs";
  // A grid (recordings x variants) is checked by ablate --check, anything else is a
  // pipeline (configs/ablations/tsdf_*.yaml are pipelines: a base and its settings).
  std::vector<fs::path> pipelines, grids;
  auto isGrid = [](const fs::path& f) {
    std::ifstream in(f);
    for (std::string line; std::getline(in, line);)
      if (line.rfind("variants:", 0) == 0) return true;
    return false;
  };
  for (const fs::path& dir : {configs, configs / "ablations"})
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ".yaml") (isGrid(e.path()) ? grids : pipelines).push_back(e.path());
  ASSERT_GE(pipelines.size(), 15u);
  ASSERT_GE(grids.size(), 7u);
  // Pipelines for data not on this machine (the dataset configs' bags, the demo's
  // recording before the demo ran): every stage, plugin and parameter still checked.
  for (const fs::path& p : pipelines) {
    const auto r = runCommand(cli("validate --skip-inputs '" + p.string() + "'"));
    EXPECT_EQ(r.exit_code, 0) << p << "\n" << r.output;
    EXPECT_NE(r.output.find(": ok ("), std::string::npos) << r.output;
  }
  // The dataset pipelines make a labelled mesh, not only a trajectory.
  for (const char* whole : {"demo.yaml", "ntu_viral.yaml", "oxford_spires.yaml"}) {
    const auto r = runCommand(cli("validate --skip-inputs '" + (configs / whole).string() + "'"));
    for (const char* stage : {"transfer=direct_projection", "integrator=semantic_tsdf", "mesher=marching_cubes"})
      EXPECT_NE(r.output.find(stage), std::string::npos) << whole << " has no " << stage << "\n" << r.output;
  }
  for (const fs::path& g : grids) {
    const auto r = runCommand(cli("ablate --check '" + g.string() + "'"));
    EXPECT_EQ(r.exit_code, 0) << g << "\n" << r.output;
    EXPECT_NE(r.output.find(": ok ("), std::string::npos) << r.output;
  }
  // The class table and the calibration files shipped beside the dataset configs load
  // (with the small simulated recording standing in for the dataset's bag).
  const auto& rec = semesh::test::smallRecording();
  TempDir d;
  writeFile(d.file("p.yaml"), semesh::test::groundTruthPoseMeshPipeline(rec));
  const auto table = runCommand(cli("validate '" + d.file("p.yaml") + "' --set classes=" + (configs / "classes/paper_multipliers.yaml").string()));
  EXPECT_EQ(table.exit_code, 0) << table.output;
  for (const char* dataset : {"ntu_viral", "oxford_spires"}) {
    const fs::path dir = configs / dataset;
    const auto r = runCommand(cli("validate '" + d.file("p.yaml") + "' --set calibration.camchain=" + (dir / "camchain.yaml").string() +
                                  " --set calibration.lidar_imu=" + (dir / "lidar_imu.yaml").string()));
    EXPECT_EQ(r.exit_code, 0) << dataset << "\n" << r.output;
  }
}

TEST(Cli, SkipInputsStillFindsAWrongParameter) {
  TempDir d;
  writeFile(d.file("p.yaml"), "source: {plugin: rosbag, path: /nowhere/recording.bag}\nodometry: {plugin: lio}\nmap: {voxel_size: 0.1}\n"
                              "integrator: {plugin: semantic_tsdf, truncation_voxel: 3}\nmesher: {plugin: marching_cubes}\n");
  const auto r = runCommand(cli("validate --skip-inputs " + d.file("p.yaml")));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(d.file("p.yaml") + ":4:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("truncation_voxels"), std::string::npos) << r.output;  // the suggestion
  // Without --skip-inputs the missing bag is what is reported, naming the file.
  writeFile(d.file("q.yaml"), "source: {plugin: rosbag, path: /nowhere/recording.bag}\nodometry: {plugin: lio}\n");
  const auto q = runCommand(cli("validate " + d.file("q.yaml")));
  EXPECT_NE(q.exit_code, 0) << q.output;
  EXPECT_NE(q.output.find("/nowhere/recording.bag"), std::string::npos) << q.output;
  const auto skip = runCommand(cli("validate --skip-inputs " + d.file("q.yaml")));
  EXPECT_EQ(skip.exit_code, 0) << skip.output;
}
