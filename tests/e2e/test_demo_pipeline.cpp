// End to end: the shipped demo pipeline, run by the semesh command on a simulated
// recording, with some masks missing (those frames go on geometry-only, counted).
#include <algorithm>
#include <cmath>
#include <set>
#include <unordered_map>

#include <gtest/gtest.h>

#include "semesh/class_table.hpp"
#include "semesh/util/ply.hpp"
#include <nlohmann/json.hpp>

#include "semesh/util/trajectory.hpp"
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
  // The uncertainty stage took each scan's points as the integrator grouped them.
  EXPECT_EQ(report["counters"]["uncertainty.scans_grouped_by_integrator"], 20);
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

TEST(DemoPipeline, LiveModelConfigRunsTheNetworkOnEveryFrame) {
  // configs/demo_live_model.yaml: the same pipeline with the shipped ONNX model in place of
  // masks on disk. The labels it transfers must still be mostly right.
  const auto& rec = smallRecording();
  TempDir d;
  const std::string cmd = std::string("'") + SEMESH_CLI + "' run '" + SEMESH_SOURCE_DIR + "/configs/demo_live_model.yaml' --quiet --out " +
                          d.file("out") + " --set source.path=" + rec.file("recording.bag") +
                          " --set 'source.topics={lidar: /os_cloud_node/points, imu: /imu/data, cameras: [/cam0/image_raw]}'" +
                          " --set calibration.camchain=" + rec.file("camchain.yaml") + " --set calibration.lidar_imu=" + rec.file("lidar_imu.yaml");
  const auto r = runCommand(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto report = nlohmann::json::parse(readFile(d.file("out/report.json")));
  EXPECT_EQ(report["counters"]["masks.model_frames"].get<long long>(), 20) << report.dump(1);  // 2 s at 10 Hz
  EXPECT_GT(report["sections"]["mask_model"]["ms_per_frame"].get<double>(), 0.0) << report.dump(1);
  EXPECT_GT(report["counters"]["transfer.points_labelled"].get<long long>(), 10000);
  const auto labels = runCommand(std::string("'") + SEMESH_CLI + "' eval labels --labelled " + d.file("out/labelled") + " --gt " +
                                 rec.file("gt_labels") + " --json " + d.file("labels.json"));
  ASSERT_EQ(labels.exit_code, 0) << labels.output;
  EXPECT_GT(nlohmann::json::parse(readFile(d.file("labels.json")))["precision"].get<double>(), 0.9) << labels.output;
}

TEST(DemoPipeline, ABrokenModelStopsTheRunAtStartUpAtItsLine) {
  const auto& rec = smallRecording();
  TempDir d;
  writeFile(d.file("not_a_model.onnx"), "<html>404</html>\n");
  const std::string common = std::string("'") + SEMESH_SOURCE_DIR + "/configs/demo_live_model.yaml' --set source.path=" +
                             rec.file("recording.bag") + " --set calibration.camchain=" + rec.file("camchain.yaml") +
                             " --set 'source.topics={lidar: /os_cloud_node/points, imu: /imu/data, cameras: [/cam0/image_raw]}'" +
                             " --set calibration.lidar_imu=" + rec.file("lidar_imu.yaml");
  for (const std::string& command : {std::string("validate"), std::string("run --quiet --out ") + d.file("out")}) {
    const auto r = runCommand(std::string("'") + SEMESH_CLI + "' " + command + " " + common + " --set masks.model=" + d.file("not_a_model.onnx"));
    EXPECT_EQ(r.exit_code, 2) << command << ": " << r.output;
    EXPECT_NE(r.output.find("masks.model"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("not_a_model.onnx"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("not an ONNX model"), std::string::npos) << r.output;
  }
  EXPECT_FALSE(boost::filesystem::exists(d.file("out/report.json")));  // nothing was run
  const auto wrong = runCommand(std::string("'") + SEMESH_CLI + "' validate " + common + " --set 'masks.class_ids=[0, 3]'");
  EXPECT_EQ(wrong.exit_code, 2) << wrong.output;
  EXPECT_NE(wrong.output.find("8 classes"), std::string::npos) << wrong.output;
}

TEST(DemoPipeline, ShippedPipelineWithLioAndLabelTransferOnASimulatedRecording) {
  // The demo as shipped (lio, three filters, direct projection), on the small recording.
  const auto& rec = smallRecording();
  TempDir d;
  const std::string cmd = std::string("'") + SEMESH_CLI + "' run '" + SEMESH_SOURCE_DIR + "/configs/demo.yaml' --no-progress --out " + d.file("out") +
                          " --set source.path=" + rec.file("recording.bag") +
                          " --set 'source.topics={lidar: /os_cloud_node/points, imu: /imu/data, cameras: [/cam0/image_raw]}'" +
                          " --set masks.path=" + rec.file("masks") + " --set calibration.camchain=" + rec.file("camchain.yaml") +
                          " --set calibration.lidar_imu=" + rec.file("lidar_imu.yaml");
  const auto r = runCommand(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto report = nlohmann::json::parse(readFile(d.file("out/report.json")));
  EXPECT_GE(report["scans"].get<int>(), 8);  // the first second initialises the filter
  // The summary starts with what was written, then why scans were skipped.
  const std::string summary = r.output.substr(r.output.find("semesh run summary"));
  EXPECT_EQ(summary.find("  wrote " + d.file("out") + ":"), summary.find('\n') + 1) << summary;
  EXPECT_NE(summary.find("mesh.ply"), std::string::npos) << summary;
  EXPECT_NE(summary.find(std::to_string(report["mesh"]["faces"].get<long long>()) + " triangles"), std::string::npos) << summary;
  EXPECT_NE(summary.find("labelled/"), std::string::npos) << summary;
  EXPECT_NE(summary.find(" skipped: " + std::to_string(report["scans_dropped"]["during_initialization"].get<int>()) +
                         " while the odometry initialised"), std::string::npos) << summary;
  EXPECT_EQ(summary.find("counters:"), std::string::npos) << summary;  // behind --verbose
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

  // The mesh: written by default (PLY and USD), near the ground-truth surface, labelled.
  SemanticMesh mesh = readSemanticMeshPly(d.file("out/mesh.ply"));
  // Into the ground truth's frame: the odometry's world frame is its own; both
  // trajectories are the IMU's, so T_gt_est = T_gt_I(t) T_est_I(t)^-1 at the first pose.
  const auto est_poses = readTumTrajectory(d.file("out/trajectory.tum"));
  const PoseTrack gt_track(readTumTrajectory(rec.file("gt_trajectory.tum")));
  ASSERT_FALSE(est_poses.empty());
  const auto gt_first = gt_track.at(est_poses.front().stamp);
  ASSERT_TRUE(gt_first.has_value());
  const Eigen::Isometry3d T = *gt_first * est_poses.front().T_W_I.inverse();
  for (MeshVertex& v : mesh.vertices) v.getVector3fMap() = (T * v.getVector3fMap().cast<double>()).cast<float>();
  EXPECT_TRUE(boost::filesystem::exists(d.file("out/mesh.usda")));
  EXPECT_FALSE(boost::filesystem::exists(d.file("out/mesh.usdz")));  // only with usdz: true
  {
    // A USD scene of objects: at most two Mesh prims per object and stuff class of the scene.
    const SemanticMesh scene = readSemanticMeshPly(rec.file("gt_mesh.ply"));
    const ClassTable ade = ClassTable::ade20k();
    std::set<std::pair<std::uint16_t, std::uint32_t>> segments;
    for (std::size_t f = 0; f < scene.faces.size(); ++f) {
      const ClassInfo* info = ade.find(scene.face_label[f]);
      segments.insert({scene.face_label[f], info && info->is_thing ? scene.face_instance[f] : 0u});
    }
    const std::string usda = readFile(d.file("out/mesh.usda"));
    std::size_t prims = 0;
    for (std::size_t at = usda.find("def Mesh "); at != std::string::npos; at = usda.find("def Mesh ", at + 1)) ++prims;
    EXPECT_GT(prims, 3u);
    EXPECT_LE(prims, 2 * segments.size()) << segments.size() << " objects and stuff classes in the scene";
  }
  ASSERT_GT(mesh.faces.size(), 5000u);
  const PlyData gt = readPly(rec.file("gt_points.ply"));
  const PlyElement* gv = gt.find("vertex");
  ASSERT_NE(gv, nullptr);
  // Nearest ground-truth sample of each mesh vertex through a 0.1 m hash grid.
  std::unordered_map<std::uint64_t, std::vector<std::size_t>> grid;
  auto cell = [](double x, double y, double z) {
    auto c = [](double v) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v / 0.1)) + (1 << 20)) & 0x1FFFFF; };
    return c(x) | c(y) << 21 | c(z) << 42;
  };
  const auto &gx = gv->scalars.at("x"), &gy = gv->scalars.at("y"), &gz = gv->scalars.at("z"), &gl = gv->scalars.at("label");
  for (std::size_t i = 0; i < gv->count; ++i) grid[cell(gx[i], gy[i], gz[i])].push_back(i);
  std::vector<double> dist;
  std::size_t labelled = 0, agree = 0;
  for (const MeshVertex& v : mesh.vertices) {
    double best = 1e9;
    std::size_t best_i = 0;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          auto it = grid.find(cell(v.x + 0.1 * dx, v.y + 0.1 * dy, v.z + 0.1 * dz));
          if (it == grid.end()) continue;
          for (std::size_t i : it->second) {
            const double dd = std::hypot(gx[i] - v.x, gy[i] - v.y, gz[i] - v.z);
            if (dd < best) {
              best = dd;
              best_i = i;
            }
          }
        }
    dist.push_back(best);
    if (best < 0.1 && v.label != kNoLabel) {
      ++labelled;
      agree += static_cast<std::uint16_t>(gl[best_i]) == v.label;
    }
  }
  std::sort(dist.begin(), dist.end());
  const double median = dist[dist.size() / 2], p90 = dist[dist.size() * 9 / 10];
  // 16 beams, 0.1 m voxels, odometry poses: a few centimetres (the full demo with
  // ground-truth poses: median 2.6 cm, p90 4.7 cm, docs/benchmarks.md).
  EXPECT_LT(median, 0.05) << "p90 " << p90;
  EXPECT_LT(p90, 0.10);
  // One small camera against a 360-degree LiDAR: a sixth of the surface gets labels.
  ASSERT_GT(labelled, mesh.vertices.size() / 10);
  EXPECT_GT(static_cast<double>(agree) / labelled, 0.85) << agree << " of " << labelled;
  std::printf("e2e mesh: %zu faces, vertex-to-ground-truth median %.4f m, p90 %.4f m, labels %.1f %% right\n", mesh.faces.size(), median,
              p90, 100.0 * agree / labelled);
}
