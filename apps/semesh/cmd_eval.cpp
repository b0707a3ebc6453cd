#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "semesh/errors.hpp"
#include "semesh/calibration.hpp"
#include "semesh/util/atomic_file.hpp"
#include "semesh/util/ply.hpp"
#include "semesh/util/trajectory.hpp"
#include "semesh/eval/label_metrics.hpp"
#include "semesh/class_table.hpp"
#include "semesh/eval/trajectory_metrics.hpp"

namespace semesh::cli {

namespace {

struct TrajArgs {
  std::string est, gt, json, align = "se3", format = "auto", est_times, gt_times;
  eval::TrajectoryEvalOptions options;
};

struct LabelArgs {
  std::string labelled, gt, json, classes = "ade20k";
  int columns = 0;
  double rate = 0;
  std::string map, trajectory, lidar_imu;  // --map: score the finished map's labels
  double map_distance = 0.1;
};

int evalTraj(TrajArgs t) {
  eval::TrajectoryEvalOptions o = t.options;
  o.align = eval::alignmentNamed(t.align).value_or(eval::Alignment::None);  // CLI11 checked the name
  const std::string& est = t.est;
  const std::string& gt = t.gt;
  const std::string& json = t.json;
  const TrajectoryFormat format = t.format == "tum" ? TrajectoryFormat::Tum : t.format == "kitti" ? TrajectoryFormat::Kitti : TrajectoryFormat::Auto;
  const auto m = eval::evaluateTrajectory(readTrajectory(est, format, t.est_times, "--est-times"),
                                          readTrajectory(gt, format, t.gt_times, "--gt-times"), o);
  std::cout << m.toText();
  if (!json.empty()) {
    writeFileAtomically(json, m.toJson().dump(2) + "\n");
  }
  return kOk;
}

int evalLabels(const LabelArgs& l) {
  const auto& [labelled, gt, json, classes, columns, rate, map, trajectory, lidar_imu, map_distance] = l;
  const ClassTable table = ClassTable::fromSpec(classes);
  std::unique_ptr<eval::MapLabels> map_labels;
  if (!map.empty())
    map_labels = std::make_unique<eval::MapLabels>(readSemanticMeshPly(map), readTumTrajectory(trajectory),
                                                   loadCalibration("", lidar_imu).T_I_L, static_cast<float>(map_distance));
  const auto m = eval::evaluateLabels(labelled, gt, columns, rate, map_labels.get());
  std::cout << m.toText(table);
  if (!json.empty()) {
    writeFileAtomically(json, m.toJson(table).dump(2) + "\n");
  }
  return kOk;
}

}  // namespace

void addEvalCommands(CLI::App& app, Action& action) {
  CLI::App* eval = app.add_subcommand("eval", "evaluate a trajectory, labels, a mesh or its uncertainty against ground truth");
  eval->require_subcommand(1, 1);

  auto t = std::make_shared<TrajArgs>();
  CLI::App* traj = eval->add_subcommand(
      "traj", "ATE (RMSE of positions after alignment) and RPE over 1, 5 and 10 m of path, poses associated by timestamp");
  traj->add_option("--est", t->est, "estimated trajectory (TUM or KITTI)")->required();
  traj->add_option("--gt", t->gt, "ground-truth trajectory (TUM or KITTI)")->required();
  traj->add_option("--format", t->format, "auto: from each file's first pose line (8 numbers: TUM, 12: KITTI)")
      ->check(CLI::IsMember({"auto", "tum", "kitti"}))->capture_default_str();
  traj->add_option("--est-times", t->est_times, "stamps of a KITTI --est (KITTI's times.txt)");
  traj->add_option("--gt-times", t->gt_times, "stamps of a KITTI --gt (KITTI's times.txt)");
  traj->add_option("--align", t->align,
                   "alignment before the ATE; poses: rigid, by positions and orientations together, the one to carry a map into the ground "
                   "truth's frame with (positions alone leave the roll about a straight path free)")
      ->check(CLI::IsMember({"se3", "sim3", "none", "poses"}))
      ->capture_default_str();
  traj->add_option("--max-diff", t->options.max_time_diff_s, "association: nearest pose within this many seconds (as evo)")
      ->check(finiteIn(0, 1e6))->capture_default_str();
  traj->add_option("--json", t->json, "also write the metrics as JSON");
  traj->callback([&action, t] { action = [t] { return evalTraj(*t); }; });

  auto l = std::make_shared<LabelArgs>();
  CLI::App* labels = eval->add_subcommand("labels", "label precision and recall per class (the transfer's, or with --map the finished map's), with the confusion matrix");
  labels->add_option("--labelled", l->labelled, "the run's labelled/ folder")->required();
  labels->add_option("--gt", l->gt, "the recording's gt_labels/ folder")->required();
  labels->add_option("--classes", l->classes, "class table for names")->capture_default_str();
  labels->add_option("--columns", l->columns, "LiDAR columns per revolution (0: from the files)")->check(wholeIn(0, 1e6))->capture_default_str();
  labels->add_option("--rate", l->rate, "LiDAR rate in Hz (0: from the files)")->check(finiteIn(0, 1e4))->capture_default_str();
  labels->add_option("--json", l->json, "also write the metrics as JSON");
  CLI::Option* map = labels->add_option("--map", l->map, "score the labels this mesh (PLY, the run's frame) gives the same points instead");
  labels->add_option("--trajectory", l->trajectory, "with --map: the run's trajectory.tum (T_W_I at each scan's end)")->needs(map);
  labels->add_option("--lidar-imu", l->lidar_imu, "with --map: the LiDAR-IMU extrinsic the run used")->needs(map);
  labels->add_option("--map-distance", l->map_distance, "with --map: a point takes the nearest face's class within this distance [m]")
      ->check(finiteIn(0.001, 10))->capture_default_str()->needs(map);
  map->needs(labels->get_option("--trajectory"))->needs(labels->get_option("--lidar-imu"));
  labels->callback([&action, l] { action = [l] { return evalLabels(*l); }; });

  addEvalMeshCommand(*eval, action);
  addEvalUncertaintyCommand(*eval, action);
  addEvalPanopticCommand(*eval, action);
}

}  // namespace semesh::cli
