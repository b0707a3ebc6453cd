// The evaluations of `semesh eval mesh|traj|panoptic`, returning their JSON as dicts; the
// package's semesh.eval module gives them keyword arguments with the command line's defaults.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "semesh/class_table.hpp"
#include "semesh/eval/mesh_metrics.hpp"
#include "semesh/eval/panoptic_metrics.hpp"
#include "semesh/eval/trajectory_metrics.hpp"
#include "semesh/errors.hpp"
#include "semesh/util/ply.hpp"
#include "semesh/util/trajectory.hpp"

namespace semesh::py {

namespace {

pyb::object evalMesh(const std::string& mesh_path, const std::string& gt_path, std::size_t samples, std::uint64_t seed, double dmax,
                     double tau, const std::vector<double>& thresholds, double gt_voxel, bool crop, double observed_voxel,
                     const Eigen::Matrix4d& align, bool icp, const std::string& distance, const std::string& classes,
                     const std::string& observed_gt, double observed_radius) {
  eval::MeshEvalOptions o;
  o.samples = samples;
  o.seed = seed;
  o.d_max = dmax;
  o.tau = tau;
  o.thresholds = thresholds;
  o.gt_voxel = gt_voxel;
  o.crop_to_gt_box = crop;
  o.observed_voxel = observed_voxel;
  o.initial = align;
  o.icp = icp;
  o.distance = eval::distanceModeFromString(distance);
  o.observed_radius = observed_radius;
  if (!(o.d_max > 0) || !(o.tau > 0) || o.samples == 0) throw pyb::value_error("dmax, tau and samples must be positive");
  if (!(observed_radius > 0)) throw pyb::value_error("observed_radius must be positive");
  const ClassTable table = ClassTable::fromSpec(classes);
  std::map<std::uint16_t, std::string> names;
  for (const ClassInfo& c : table.all()) names[c.id] = c.name;
  nlohmann::json j;
  {
    pyb::gil_scoped_release unlocked;
    const SemanticMesh mesh = readSemanticMeshPly(mesh_path);
    std::optional<SemanticMesh> gt_mesh;
    if (o.distance == eval::DistanceMode::Surface) {
      gt_mesh = eval::loadGroundTruthMesh(gt_path);
      if (!gt_mesh) throw DataError(gt_path, "distance='surface' needs the ground truth as a mesh (a PLY with faces)");
    }
    std::vector<eval::SamplePoint> observed;
    if (!observed_gt.empty()) {
      observed = eval::loadObservedPoints(observed_gt);
      o.observed_gt = &observed;
    }
    j = evaluateMesh(mesh, eval::loadGroundTruth(gt_path, o.samples, o.seed), o, gt_mesh ? &*gt_mesh : nullptr).toJson(names);
  }
  return toPython(j);
}

pyb::object evalTraj(const std::string& est, const std::string& gt, const std::string& align, double max_diff, const std::string& format,
                     const std::string& est_times, const std::string& gt_times) {
  eval::TrajectoryEvalOptions o;
  const auto named = eval::alignmentNamed(align);
  if (!named) throw pyb::value_error("align must be 'se3', 'sim3', 'none' or 'poses'");
  o.align = *named;
  o.max_time_diff_s = max_diff;
  const TrajectoryFormat f = format == "tum" ? TrajectoryFormat::Tum : format == "kitti" ? TrajectoryFormat::Kitti : TrajectoryFormat::Auto;
  return toPython(eval::evaluateTrajectory(readTrajectory(est, f, est_times, "est_times"), readTrajectory(gt, f, gt_times, "gt_times"), o).toJson());
}

pyb::object evalPanoptic(const std::string& mesh_path, const std::string& gt_path, const Eigen::Matrix4d& align, double density, double max_distance,
                         std::uint64_t seed, const std::string& classes) {
  const ClassTable table = ClassTable::fromSpec(classes);
  nlohmann::json j;
  {
    pyb::gil_scoped_release unlocked;
    const eval::LabelledSurfaceSamples rec = eval::sampleFaces(readSemanticMeshPly(mesh_path), density, seed);
    if (rec.points.empty()) throw DataError(mesh_path, "has no surface to evaluate");
    const eval::LabelledSurfaceSamples gt = eval::loadPanopticGroundTruth(gt_path, density, seed + 1);
    j = eval::evaluatePanoptic(eval::panopticSamples(rec, gt, align, max_distance, false), table, eval::PanopticOptions{}).toJson(table);
  }
  return toPython(j);
}

}  // namespace

void addEval(pyb::module_& m) {
  m.def("_eval_mesh", &evalMesh);
  m.def("_eval_traj", &evalTraj);
  m.def("_eval_panoptic", &evalPanoptic);
}

}  // namespace semesh::py
