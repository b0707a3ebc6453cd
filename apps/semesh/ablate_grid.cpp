#include "ablate_grid.hpp"

#include <cstdio>
#include <sstream>

#include <boost/filesystem.hpp>
#include <yaml-cpp/yaml.h>

#include "child_run.hpp"
#include "commands.hpp"
#include "semesh/errors.hpp"

namespace fs = boost::filesystem;

namespace semesh::cli {

const char* kGridHelp =
    "The grid:\n"
    "    base: pipeline.yaml                 # relative to the grid file\n"
    "    recordings:\n"
    "      - {name: hall, set: [source.path=..., ...], gt: gt_points.ply, gt_trajectory: gt.tum}\n"
    "      # gt_trajectory: the run's trajectory is evaluated, and its alignment brings the\n"
    "      # mesh into the ground truth's frame before the mesh metrics; gt_observed: the points\n"
    "      # the sensor hit (the simulator's gt_observed.ply): completeness only of the ground\n"
    "      # truth within eval.observed_radius (0.10 m) of them\n"
    "    variants:\n"
    "      - {name: geometry_only, set: [integrator.semantics=false]}\n"
    "      - {name: semantic_full, set: []}\n"
    "    eval: {samples: 500000, dmax: 1.0, tau: 0.30, thresholds: [0.03, 0.05, 0.10, 0.20, 0.30], observed_voxel: 0,\n"
    "           distance: points}              # or surface: to the nearest triangle (gt must be a mesh)\n"
    "    panoptic: false                     # true: panoptic quality of each run's classes and instances too\n"
    "    labels: [railing]                   # per-class label precision and recall of these classes, the\n"
    "                                        # transfer's and the finished map's (`eval labels` with and without\n"
    "                                        # --map); recordings then need gt_labels: their gt_labels/ folder\n"
    "                                        # (gt must carry instances, as the simulator's gt_mesh.ply does)\n"
    "    pictures: false                     # true: each run's mesh and error map as PNGs in results.md\n"
    "    pictures_camera: iso                # top, iso or fit\n"
    "  Relative paths in `set` and `gt` resolve against the grid file's folder.\n";

namespace {

std::string at(const YAML::Node& n, const std::string& file) {
  return file + ":" + std::to_string(n.Mark().line + 1) + ":" + std::to_string(n.Mark().column + 1);
}

std::vector<Named> readNamed(const YAML::Node& list, const std::string& key, const Grid& g) {
  if (!list || !list.IsSequence() || list.size() == 0)
    throw ConfigError(SourceLocation{g.file, -1, -1, ""}, "'" + key + "' must be a non-empty list of {name, set}");
  std::vector<Named> out;
  for (const auto& item : list) {
    Named n;
    if (!item["name"]) throw ConfigError(SourceLocation{g.file, item.Mark().line + 1, item.Mark().column + 1, ""}, "an entry of '" + key + "' has no name");
    n.name = item["name"].as<std::string>();
    if (n.name.find_first_of("/\\ ") != std::string::npos)
      throw ConfigError(SourceLocation{g.file, item.Mark().line + 1, item.Mark().column + 1, ""}, "name '" + n.name + "' may not contain '/', '\\' or spaces");
    if (item["set"])
      for (const auto& s : item["set"]) n.set.push_back(s.as<std::string>());
    auto path = [&](const char* k) {
      if (!item[k]) return std::string();
      const fs::path p(item[k].as<std::string>());
      return (p.is_absolute() ? p : fs::path(g.dir) / p).lexically_normal().string();
    };
    n.gt = path("gt");
    n.gt_trajectory = path("gt_trajectory");
    n.gt_labels = path("gt_labels");
    n.gt_observed = path("gt_observed");
    out.push_back(n);
  }
  return out;
}

}  // namespace

Grid readGrid(const std::string& file) {
  Grid g;
  g.file = file;
  g.dir = fs::absolute(fs::path(file)).parent_path().string();
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::Exception& e) {
    throw ConfigError(SourceLocation{file, e.mark.line + 1, e.mark.column + 1, ""}, "not valid YAML: " + e.msg);
  }
  if (!root.IsMap() || !root["base"]) throw ConfigError(SourceLocation{file, 1, 1, ""}, "a grid needs 'base', 'recordings' and 'variants'");
  const fs::path base(root["base"].as<std::string>());
  g.base = (base.is_absolute() ? base : fs::path(g.dir) / base).lexically_normal().string();
  if (!fs::exists(g.base)) throw ConfigError(SourceLocation{file, root["base"].Mark().line + 1, root["base"].Mark().column + 1, ""}, "'base': no such file " + g.base);
  g.recordings = readNamed(root["recordings"], "recordings", g);
  g.variants = readNamed(root["variants"], "variants", g);
  for (const Named& r : g.recordings)
    if (r.gt.empty()) throw ConfigError(SourceLocation{file, -1, -1, ""}, "recording '" + r.name + "' has no 'gt' (a ground-truth mesh or cloud)");
  if (const YAML::Node e = root["eval"]) {
    if (e["samples"]) g.eval.samples = e["samples"].as<std::size_t>();
    if (e["dmax"]) g.eval.d_max = e["dmax"].as<double>();
    if (e["tau"]) g.eval.tau = e["tau"].as<double>();
    if (e["thresholds"]) g.eval.thresholds = e["thresholds"].as<std::vector<double>>();
    if (e["observed_voxel"]) g.eval.observed_voxel = e["observed_voxel"].as<double>();
    if (e["gt_voxel"]) g.eval.gt_voxel = e["gt_voxel"].as<double>();
    if (e["observed_radius"]) g.eval.observed_radius = e["observed_radius"].as<double>();
    if (const YAML::Node d = e["distance"]) {
      try {
        g.eval.distance = eval::distanceModeFromString(d.as<std::string>());
      } catch (const std::exception& x) {
        throw ConfigError(SourceLocation{file, d.Mark().line + 1, d.Mark().column + 1, ""}, std::string("eval.") + x.what());
      }
    }
  }
  if (root["jobs"]) g.jobs = root["jobs"].as<int>();
  if (root["pictures"]) g.pictures = root["pictures"].as<bool>();
  if (root["panoptic"]) g.panoptic = root["panoptic"].as<bool>();
  if (const YAML::Node l = root["labels"]) {
    if (!l.IsSequence()) throw ConfigError(SourceLocation{file, l.Mark().line + 1, l.Mark().column + 1, ""}, "'labels': expected a list of class names");
    for (const auto& c : l) g.label_classes.push_back(c.as<std::string>());
    for (const Named& r : g.recordings)
      if (r.gt_labels.empty())
        throw ConfigError(SourceLocation{file, l.Mark().line + 1, l.Mark().column + 1, ""},
                          "'labels' needs every recording's gt_labels (recording '" + r.name + "' has none)");
  }
  if (root["pictures_camera"]) g.pictures_camera = root["pictures_camera"].as<std::string>();
  (void)at;
  return g;
}

std::string fingerprint(const Grid& g, const Named& rec, const Named& var) {
  std::string text = pipelineFilesText(g.base);
  for (const auto& s : rec.set) text += "\nR " + s;
  for (const auto& s : var.set) text += "\nV " + s;
  std::ostringstream e;
  e << g.eval.samples << ' ' << g.eval.d_max << ' ' << g.eval.tau << ' ' << g.eval.observed_voxel << ' ' << g.eval.gt_voxel;
  for (double t : g.eval.thresholds) e << ' ' << t;
  if (g.eval.distance == eval::DistanceMode::Surface) e << " surface";
  if (g.pictures) e << " pictures " << g.pictures_camera;
  if (g.panoptic) e << " panoptic";
  for (const auto& c : g.label_classes) e << " labels " << c;
  if (!rec.gt_observed.empty()) e << " observed " << g.eval.observed_radius;
  text += "\nE " + e.str() + "\n" + rec.gt + "\n" + rec.gt_labels + "\n" + (rec.gt_observed.empty() ? "" : rec.gt_observed + "\n") +
          SEMESH_VERSION_STRING;
  return crcHex(text);
}


std::vector<GridTask> gridTasks(const Grid& g) {
  std::vector<GridTask> tasks;
  for (const Named& r : g.recordings)
    for (const Named& v : g.variants) tasks.push_back({&r, &v});
  return tasks;
}

std::string taskDir(const std::string& out, const GridTask& t) { return out + "/" + t.rec->name + "/" + t.var->name; }

}  // namespace semesh::cli
