// `semesh ablate` end to end on a small simulated recording: runs, tables, plots, reuse,
// and meshes from an odometry frame aligned to the ground truth's.
#include <fstream>
#include <sstream>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sim_recording.hpp"
#include "test_support.hpp"

using namespace semesh;
using semesh::test::readFile;
using semesh::test::runCommand;
using semesh::test::TempDir;
using semesh::test::writeFile;

namespace {

/// A grid of the demo pipeline (masks, transfer, instances) with ground-truth poses on the
/// small recording: `recording_keys` go under the recording, `variants_and_keys` after
/// "variants:".
std::string demoGrid(const test::SimRecording& rec, const std::string& recording_keys, const std::string& variants_and_keys) {
  return std::string("base: ") + SEMESH_SOURCE_DIR + "/configs/demo.yaml\n"
         "recordings:\n"
         "  - name: small\n"
         "    set: [source.path=" + rec.file("recording.bag") + ", \"source.topics={lidar: /os_cloud_node/points, imu: /imu/data, cameras: [/cam0/image_raw]}\", "
         "masks.path=" + rec.file("masks") + ", calibration.camchain=" + rec.file("camchain.yaml") + ", calibration.lidar_imu=" +
         rec.file("lidar_imu.yaml") + ", odometry.plugin=trajectory_file, odometry.path=" + rec.file("gt_trajectory.tum") + "]\n"
         "    gt: " + rec.file("gt_mesh.ply") + "\n" + recording_keys +
         "variants:\n" + variants_and_keys +
         "eval: {samples: 20000, thresholds: [0.1, 0.3]}\n";
}

}  // namespace

TEST(Ablate, RunsAGridWritesTablesAndPlotsAndReusesFinishedRuns) {
  const auto& rec = test::smallRecording();
  TempDir d;
  writeFile(d.file("base.yaml"),
            test::groundTruthPoseMeshPipeline(rec));
  auto grid = [&](const std::string& second_voxel) {
    writeFile(d.file("grid.yaml"),
              "base: base.yaml\n"
              "recordings:\n"
              "  - {name: small, set: [], gt: " + rec.file("gt_points.ply") + ", gt_trajectory: " + rec.file("gt_trajectory.tum") + "}\n"
              "variants:\n"
              "  - {name: geometry_only, set: [integrator.semantics=false]}\n"
              "  - {name: coarse, set: [map.voxel_size=" + second_voxel + "]}\n"
              "eval: {samples: 20000, thresholds: [0.05, 0.1, 0.3]}\n");
  };
  grid("0.2");
  const std::string cmd = std::string("'") + SEMESH_CLI + "' ablate " + d.file("grid.yaml") + " --out " + d.file("out") + " --jobs 2";
  const auto first = runCommand(cmd);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_NE(first.output.find("ran 2, reused 0, failed 0"), std::string::npos) << first.output;
  const std::string csv = readFile(d.file("out/results.csv"));
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3) << csv;  // header + 2 runs
  EXPECT_NE(csv.find("small,geometry_only,"), std::string::npos);
  const std::string md = readFile(d.file("out/results.md"));
  EXPECT_NE(md.find("| Method | Acc. (cm) | Comp. (%) | F1 (%) |"), std::string::npos) << md;
  EXPECT_NE(md.find("| coarse |"), std::string::npos);
  EXPECT_NE(md.find("carried into the ground truth's frame by its own run's trajectory alignment"), std::string::npos) << md;
  for (const char* png : {"out/f1_vs_threshold_small.png", "out/f1_variants_small.png"})
    EXPECT_GT(boost::filesystem::file_size(d.file(png)), 1000u) << png;
  // The same grid again: nothing runs. Then one variant changes: only it runs.
  const auto again = runCommand(cmd);
  EXPECT_NE(again.output.find("ran 0, reused 2, failed 0"), std::string::npos) << again.output;
  grid("0.15");
  const auto changed = runCommand(cmd);
  EXPECT_NE(changed.output.find("ran 1, reused 1, failed 0"), std::string::npos) << changed.output;
  // A grid naming a missing base is a clear error with the file named.
  writeFile(d.file("bad.yaml"), "base: nowhere.yaml\nrecordings: []\nvariants: []\n");
  const auto bad = runCommand(std::string("'") + SEMESH_CLI + "' ablate " + d.file("bad.yaml") + " --out " + d.file("bad_out"));
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("nowhere.yaml"), std::string::npos) << bad.output;
}

TEST(Ablate, PanopticPutsEvalPanopticsFiguresInTheTables) {
  const auto& rec = test::smallRecording();
  TempDir d;
  writeFile(d.file("grid.yaml"), demoGrid(rec, "", "  - {name: full, set: []}\npanoptic: true\n"));
  const auto r = runCommand(std::string("'") + SEMESH_CLI + "' ablate " + d.file("grid.yaml") + " --out " + d.file("out"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string md = readFile(d.file("out/results.md"));
  EXPECT_NE(md.find("| small | PQ | PQ things | PQ stuff | objects whole (%) | instances per object |"), std::string::npos) << md;
  const nlohmann::json result = nlohmann::json::parse(readFile(d.file("out/small/full/ablate_result.json")));
  ASSERT_TRUE(result.contains("panoptic")) << result.dump();
  // The same figures as `semesh eval panoptic` with its defaults on the run's mesh.
  const auto e = runCommand(std::string("'") + SEMESH_CLI + "' eval panoptic --mesh " + d.file("out/small/full/mesh.ply") + " --gt " +
                            rec.file("gt_mesh.ply") + " --json " + d.file("pq.json"));
  ASSERT_EQ(e.exit_code, 0) << e.output;
  const nlohmann::json pq = nlohmann::json::parse(readFile(d.file("pq.json")));
  EXPECT_DOUBLE_EQ(result["panoptic"]["pq"].get<double>(), pq["pq"].get<double>());
  EXPECT_DOUBLE_EQ(result["panoptic"]["objects_whole"].get<double>(), pq["objects_whole"].get<double>());
  EXPECT_GT(pq["pq"].get<double>(), 0.0);
  const std::string csv = readFile(d.file("out/results.csv"));
  EXPECT_NE(csv.find(",pq,pq_thing,pq_stuff,objects_whole,instances_per_object,"), std::string::npos) << csv;
}

TEST(Ablate, LabelsPutEvalLabelsFiguresInTheTables) {
  const auto& rec = test::smallRecording();
  TempDir d;
  // ablate asks for the labelled scans itself, whatever the variant says
  writeFile(d.file("grid.yaml"), demoGrid(rec, "    gt_labels: " + rec.file("gt_labels") + "\n",
                                          "  - {name: full, set: [transfer.write_labelled=false]}\nlabels: [wall, railing]\n"));
  const auto r = runCommand(std::string("'") + SEMESH_CLI + "' ablate " + d.file("grid.yaml") + " --out " + d.file("out"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string md = readFile(d.file("out/results.md"));
  EXPECT_NE(md.find("| small | labels: precision / coverage (%) | map's labels: precision / coverage (%) | wall: precision / recall (%) |"),
            std::string::npos) << md;
  const nlohmann::json result = nlohmann::json::parse(readFile(d.file("out/small/full/ablate_result.json")));
  ASSERT_TRUE(result.contains("labels")) << result.dump();
  // The same figures as `semesh eval labels` on the run's labelled scans, without and with --map.
  const std::string run = d.file("out/small/full/");
  const auto plain = runCommand(std::string("'") + SEMESH_CLI + "' eval labels --labelled " + run + "labelled --gt " + rec.file("gt_labels") +
                                " --json " + d.file("l.json"));
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  const auto mapped = runCommand(std::string("'") + SEMESH_CLI + "' eval labels --labelled " + run + "labelled --gt " + rec.file("gt_labels") +
                                 " --map " + run + "mesh.ply --trajectory " + run + "trajectory.tum --lidar-imu " + rec.file("lidar_imu.yaml") +
                                 " --json " + d.file("m.json"));
  ASSERT_EQ(mapped.exit_code, 0) << mapped.output;
  const nlohmann::json l = nlohmann::json::parse(readFile(d.file("l.json"))), m = nlohmann::json::parse(readFile(d.file("m.json")));
  EXPECT_DOUBLE_EQ(result["labels"]["transfer"]["precision"].get<double>(), l["precision"].get<double>());
  EXPECT_DOUBLE_EQ(result["labels"]["map"]["coverage"].get<double>(), m["coverage"].get<double>());
  EXPECT_DOUBLE_EQ(result["labels"]["map"]["classes"]["wall"]["recall"].get<double>(), m["per_class"]["wall"]["recall"].get<double>());
  EXPECT_GT(m["per_class"]["wall"]["precision"].get<double>(), 0.9) << mapped.output;  // the points land on their own surfaces
  EXPECT_NE(l["precision"], m["precision"]);  // two different evaluations
  const std::string csv = readFile(d.file("out/results.csv"));
  EXPECT_NE(csv.find(",labels_precision,labels_coverage,labels_wall_precision,labels_wall_recall,"), std::string::npos) << csv;
  // A recording without gt_labels is refused up front, naming the grid.
  std::string grid = readFile(d.file("grid.yaml"));
  grid.erase(grid.find("    gt_labels:"), grid.find("variants:") - grid.find("    gt_labels:"));
  writeFile(d.file("no_gt.yaml"), grid);
  const auto bad = runCommand(std::string("'") + SEMESH_CLI + "' ablate " + d.file("no_gt.yaml") + " --out " + d.file("bad"));
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("recording 'small' has none"), std::string::npos) << bad.output;
}

TEST(Ablate, AnOdometryFrameIsAlignedToTheGroundTruthBeforeTheMeshIsCompared) {
  const auto& rec = test::smallRecording();
  TempDir d;
  writeFile(d.file("base.yaml"), test::groundTruthPoseMeshPipeline(rec));
  // The ground-truth poses in another world frame (turned 30 degrees about z, moved), as
  // an odometry that starts at its own origin would give them.
  const Eigen::Isometry3d T = Eigen::Translation3d(5, -3, 1) * Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitZ());
  {
    std::ifstream in(rec.file("gt_trajectory.tum"));
    std::ofstream out(d.file("moved.tum"));
    out.precision(17);
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream ss(line);
      double t, x, y, z, qx, qy, qz, qw;
      ss >> t >> x >> y >> z >> qx >> qy >> qz >> qw;
      const Eigen::Vector3d p = T * Eigen::Vector3d(x, y, z);
      const Eigen::Quaterniond q = Eigen::Quaterniond(T.rotation()) * Eigen::Quaterniond(qw, qx, qy, qz);
      out << t << ' ' << p.x() << ' ' << p.y() << ' ' << p.z() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
    }
  }
  auto writeGrid = [&](const std::string& distance) {
    writeFile(d.file("grid.yaml"),
              "base: base.yaml\n"
              "recordings:\n"
              "  - {name: same_frame, set: [], gt: " + rec.file("gt_mesh.ply") + ", gt_trajectory: " + rec.file("gt_trajectory.tum") + "}\n"
              "  - {name: moved_frame, set: [odometry.path=" + d.file("moved.tum") + "], gt: " + rec.file("gt_mesh.ply") +
              ", gt_trajectory: " + rec.file("gt_trajectory.tum") + "}\n"
              "variants:\n"
              "  - {name: geometry_only, set: [integrator.semantics=false]}\n"
              "eval: {samples: 20000, thresholds: [0.05, 0.1, 0.3], distance: " + distance + "}\n");
  };
  writeGrid("surface");
  const std::string cmd = std::string("'") + SEMESH_CLI + "' ablate " + d.file("grid.yaml") + " --out " + d.file("out") + " --jobs 2";
  const auto run = runCommand(cmd);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  auto result = [&](const std::string& name) {
    return nlohmann::json::parse(readFile(d.file("out/" + name + "/geometry_only/ablate_result.json")));
  };
  const auto same = result("same_frame"), moved = result("moved_frame");
  EXPECT_EQ(same["mesh"]["distance"], "surface");
  EXPECT_LT(moved["ate_rmse_m"].get<double>(), 1e-3);  // the same poses, once aligned
  EXPECT_GT(same["mesh"]["at_tau"]["f1_percent"].get<double>(), 50.0);
  // Not equal: the voxel grid lies differently in the turned frame (about half a point
  // of F1 here); unaligned, the meshes would hardly overlap.
  EXPECT_NEAR(moved["mesh"]["at_tau"]["f1_percent"].get<double>(), same["mesh"]["at_tau"]["f1_percent"].get<double>(), 2.0);
  EXPECT_NEAR(moved["mesh"]["at_tau"]["acc_rmse_m"].get<double>(), same["mesh"]["at_tau"]["acc_rmse_m"].get<double>(), 2e-3);
  // An unknown distance mode names the grid file and the choices.
  writeGrid("triangles");
  const auto bad = runCommand(cmd);
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("grid.yaml"), std::string::npos) << bad.output;
  EXPECT_NE(bad.output.find("points or surface"), std::string::npos) << bad.output;
}

TEST(Ablate, AnObservedGroundTruthLimitsCompletenessAsEvalMeshDoes) {
  const auto& rec = test::smallRecording();
  TempDir d;
  writeFile(d.file("base.yaml"), test::groundTruthPoseMeshPipeline(rec));
  writeFile(d.file("grid.yaml"),
            "base: base.yaml\n"
            "recordings:\n"
            "  - {name: small, set: [], gt: " + rec.file("gt_mesh.ply") + ", gt_observed: " + rec.file("gt_observed.ply") + "}\n"
            "variants:\n"
            "  - {name: geometry_only, set: [integrator.semantics=false]}\n"
            "eval: {samples: 20000, thresholds: [0.05, 0.1], tau: 0.1, distance: surface, observed_radius: 0.08}\n");
  const auto run = runCommand(std::string("'") + SEMESH_CLI + "' ablate " + d.file("grid.yaml") + " --out " + d.file("out"));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto result = nlohmann::json::parse(readFile(d.file("out/small/geometry_only/ablate_result.json")));
  const auto e = runCommand(std::string("'") + SEMESH_CLI + "' eval mesh --mesh " + d.file("out/small/geometry_only/mesh.ply") + " --gt " +
                            rec.file("gt_mesh.ply") + " --samples 20000 --thresholds 0.05,0.1 --tau 0.1 --distance surface --observed-gt " +
                            rec.file("gt_observed.ply") + " --observed-radius 0.08 --json " + d.file("m.json"));
  ASSERT_EQ(e.exit_code, 0) << e.output;
  const auto m = nlohmann::json::parse(readFile(d.file("m.json")));
  ASSERT_TRUE(result["mesh"].contains("gt_points_unobserved")) << result.dump();
  EXPECT_GT(result["mesh"]["gt_points_unobserved"].get<std::size_t>(), 0u);
  EXPECT_EQ(result["mesh"]["gt_points_unobserved"], m["gt_points_unobserved"]);
  EXPECT_DOUBLE_EQ(result["mesh"]["at_tau"]["comp_percent"].get<double>(), m["at_tau"]["comp_percent"].get<double>());
  EXPECT_DOUBLE_EQ(result["mesh"]["observed_radius_m"].get<double>(), 0.08);
}
