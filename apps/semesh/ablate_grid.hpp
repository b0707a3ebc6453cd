#pragma once
// The grid of `semesh ablate`: a base pipeline, recordings and variants, the evaluation
// settings; read from its YAML file, shared by the executors (local threads, Slurm).
#include <string>
#include <vector>

#include "semesh/eval/mesh_metrics.hpp"

namespace semesh::cli {

/// The grid file's format, for --help.
extern const char* kGridHelp;

struct Named {
  std::string name;
  std::vector<std::string> set;
  std::string gt, gt_trajectory, gt_labels, gt_observed;
};

struct Grid {
  std::string file, dir, base;
  std::vector<Named> recordings, variants;
  eval::MeshEvalOptions eval;
  int jobs = 0;
  bool panoptic = false;              ///< per run: `eval panoptic`'s PQ, objects whole, instances per object
  std::vector<std::string> label_classes;  ///< per run: `eval labels` (transfer and map) of these classes
  bool pictures = false;              ///< per run: mesh / error pictures beside the numbers
  std::string pictures_camera = "iso";
};


/// Reads and checks a grid file (errors name the file and line).
Grid readGrid(const std::string& file);

/// What a run depends on: the base file (and any file it is a variant of), the overrides,
/// the evaluation options and the semesh build. A finished run with the same fingerprint
/// is reused.
std::string fingerprint(const Grid& g, const Named& rec, const Named& var);

/// The runs of a grid in executor order: every variant of the first recording, then of the
/// next; a task's index is its place in this order (and its Slurm array index).
struct GridTask {
  const Named* rec;
  const Named* var;
};
std::vector<GridTask> gridTasks(const Grid& g);

/// Where a task's run and its result live: OUT/<recording>/<variant>.
std::string taskDir(const std::string& out, const GridTask& t);

}  // namespace semesh::cli
