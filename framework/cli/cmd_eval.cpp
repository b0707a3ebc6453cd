#include <cstdio>
#include <fstream>
#include <iostream>

#include "commands.hpp"
#include "semesh/errors.hpp"
#include "semesh/trajectory.hpp"
#include "label_metrics.hpp"
#include "semesh/class_table.hpp"
#include "trajectory_metrics.hpp"

namespace semesh::cli {

namespace {

const char* kEvalUsage =
    "usage: semesh eval traj --est EST.tum --gt GT.tum [--align se3|sim3|none] [--max-diff S] [--json OUT]\n"
    "  ATE (RMSE of positions after alignment) and RPE over 1, 5 and 10 m of path, with\n"
    "  poses associated by timestamp (nearest within --max-diff, default 0.01 s, as evo).\n"
    "       semesh eval labels --labelled OUT/labelled --gt REC/gt_labels [--classes T] [--json OUT]\n"
    "  label-transfer precision and coverage per class, with the confusion matrix.\n"
    "       semesh eval mesh --mesh M.ply --gt G.ply|G.pcd [...]\n"
    "  mesh accuracy, completeness and F1, per threshold and class (semesh eval mesh --help).\n"
    "       semesh eval uncertainty --mesh M.ply --gt-mesh G.ply [...]\n"
    "  where uncertainty flags land against ground-truth creases and class boundaries.\n";

int evalTraj(const Args& args) {
  std::string est, gt, json;
  eval::TrajectoryEvalOptions o;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    const bool has = i + 1 < args.size();
    if (a == "--est" && has) est = args[++i];
    else if (a == "--gt" && has) gt = args[++i];
    else if (a == "--json" && has) json = args[++i];
    else if (a == "--max-diff" && has) o.max_time_diff_s = std::stod(args[++i]);
    else if (a == "--align" && has) {
      const std::string v = args[++i];
      if (v == "se3") o.align = eval::Alignment::SE3;
      else if (v == "sim3") o.align = eval::Alignment::Sim3;
      else if (v == "none") o.align = eval::Alignment::None;
      else {
        std::fprintf(stderr, "semesh eval traj: --align is se3, sim3 or none, got '%s'\n", v.c_str());
        return kUsage;
      }
    } else {
      std::fprintf(stderr, "semesh eval traj: unexpected '%s'\n%s", a.c_str(), kEvalUsage);
      return kUsage;
    }
  }
  if (est.empty() || gt.empty()) {
    std::fputs(kEvalUsage, stderr);
    return kUsage;
  }
  const auto m = eval::evaluateTrajectory(readTumTrajectory(est), readTumTrajectory(gt), o);
  std::cout << m.toText();
  if (!json.empty()) {
    std::ofstream out(json);
    out << m.toJson().dump(2) << "\n";
    if (!out) throw DataError(json, "cannot write");
  }
  return kOk;
}

int evalLabels(const Args& args) {
  std::string labelled, gt, json, classes = "ade20k";
  int columns = 0;
  double rate = 0;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    const bool has = i + 1 < args.size();
    if (a == "--labelled" && has) labelled = args[++i];
    else if (a == "--gt" && has) gt = args[++i];
    else if (a == "--json" && has) json = args[++i];
    else if (a == "--classes" && has) classes = args[++i];
    else if (a == "--columns" && has) columns = std::stoi(args[++i]);
    else if (a == "--rate" && has) rate = std::stod(args[++i]);
    else {
      std::fprintf(stderr, "semesh eval labels: unexpected '%s'\n%s", a.c_str(), kEvalUsage);
      return kUsage;
    }
  }
  if (labelled.empty() || gt.empty()) {
    std::fputs(kEvalUsage, stderr);
    return kUsage;
  }
  const ClassTable table = ClassTable::fromSpec(classes);
  const auto m = eval::evaluateLabels(labelled, gt, columns, rate);
  std::cout << m.toText(table);
  if (!json.empty()) {
    std::ofstream out(json);
    out << m.toJson(table).dump(2) << "\n";
    if (!out) throw DataError(json, "cannot write");
  }
  return kOk;
}

}  // namespace

int cmdEval(const Args& args) {
  if (!args.empty() && args[0] == "traj") return evalTraj(Args(args.begin() + 1, args.end()));
  if (!args.empty() && args[0] == "labels") return evalLabels(Args(args.begin() + 1, args.end()));
  if (!args.empty() && args[0] == "mesh") return evalMesh(Args(args.begin() + 1, args.end()));
  if (!args.empty() && args[0] == "uncertainty") return evalUncertainty(Args(args.begin() + 1, args.end()));
  std::fputs(kEvalUsage, stderr);
  return kUsage;
}

}  // namespace semesh::cli
