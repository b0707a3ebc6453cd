// `semesh ablate GRID.yaml`: every variant of a base pipeline on every recording, each run
// in its own process and folder, evaluated against the recording's ground truth, with
// a table, a CSV and plots. Finished runs whose configuration did not change are reused.
#include <atomic>
#include <memory>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include <boost/crc.hpp>
#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "ablation_plots.hpp"
#include "commands.hpp"
#include "semesh/util/atomic_file.hpp"
#include "semesh/viewer/display.hpp"
#include "eval_pictures.hpp"
#include "semesh/eval/mesh_metrics.hpp"
#include "semesh/eval/label_metrics.hpp"
#include "semesh/eval/panoptic_metrics.hpp"
#include "semesh/class_table.hpp"
#include "semesh/host/config.hpp"
#include "semesh/host/pipeline.hpp"
#include "semesh/errors.hpp"
#include "semesh/util/ply.hpp"
#include "semesh/util/trajectory.hpp"
#include "semesh/eval/trajectory_metrics.hpp"

namespace fs = boost::filesystem;

namespace semesh::cli {

namespace {

const char* kGridHelp =
    "The grid:\n"
    "    base: pipeline.yaml                 # relative to the grid file\n"
    "    recordings:\n"
    "      - {name: hall, set: [source.path=..., ...], gt: gt_points.ply, gt_trajectory: gt.tum}\n"
    "      # gt_trajectory: the run's trajectory is evaluated, and its alignment brings the\n"
    "      # mesh into the ground truth's frame before the mesh metrics\n"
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

struct Named {
  std::string name;
  std::vector<std::string> set;
  std::string gt, gt_trajectory, gt_labels;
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

/// Off-screen rendering is serialised: one VTK window at a time in this process.
std::mutex g_render_mutex;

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
    out.push_back(n);
  }
  return out;
}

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

/// What a run depends on: the base file (and any file it is a variant of), the overrides,
/// the evaluation options and the semesh build.
std::string fingerprint(const Grid& g, const Named& rec, const Named& var) {
  std::string text = readWholeFile(g.base);
  const YAML::Node b = YAML::LoadFile(g.base);
  if (b["base"]) {
    const fs::path inner(b["base"].as<std::string>());
    text += readWholeFile((inner.is_absolute() ? inner : fs::path(g.base).parent_path() / inner).string());
  }
  for (const auto& s : rec.set) text += "\nR " + s;
  for (const auto& s : var.set) text += "\nV " + s;
  std::ostringstream e;
  e << g.eval.samples << ' ' << g.eval.d_max << ' ' << g.eval.tau << ' ' << g.eval.observed_voxel << ' ' << g.eval.gt_voxel;
  for (double t : g.eval.thresholds) e << ' ' << t;
  if (g.eval.distance == eval::DistanceMode::Surface) e << " surface";
  if (g.pictures) e << " pictures " << g.pictures_camera;
  if (g.panoptic) e << " panoptic";
  for (const auto& c : g.label_classes) e << " labels " << c;
  text += "\nE " + e.str() + "\n" + rec.gt + "\n" + rec.gt_labels + "\n" + SEMESH_VERSION_STRING;
  boost::crc_32_type crc;
  crc.process_bytes(text.data(), text.size());
  char hex[16];
  std::snprintf(hex, sizeof hex, "%08x", crc.checksum());
  return hex;
}

/// A recording's ground truth, loaded once: its points (or mesh samples), and the mesh
/// itself when it is one (surface distances need it).
struct GroundTruth {
  std::vector<eval::SamplePoint> points;
  std::optional<SemanticMesh> mesh;
  std::optional<eval::LabelledSurfaceSamples> panoptic;  ///< with `panoptic: true`
  Eigen::Isometry3d T_I_L = Eigen::Isometry3d::Identity();  ///< with `labels`: the runs' LiDAR-IMU extrinsic
};

/// `eval labels`' figures of one run: overall, and precision / recall of the grid's classes.
nlohmann::json labelFigures(const eval::LabelMetrics& m, const ClassTable& classes, const std::vector<std::string>& names) {
  const nlohmann::json all = m.toJson(classes);
  nlohmann::json j = {{"precision", all["precision"]}, {"coverage", all["coverage"]}, {"classes", nlohmann::json::object()}};
  for (const auto& n : names) {
    const bool seen = all["per_class"].contains(n);
    j["classes"][n] = {{"precision", seen ? all["per_class"][n]["precision"].get<double>() : 0.0},
                       {"recall", seen ? all["per_class"][n]["recall"].get<double>() : 0.0}};
  }
  return j;
}

nlohmann::json runOne(const Grid& g, const Named& rec, const Named& var, const std::string& out_dir, const GroundTruth& gt,
                      const std::map<std::uint16_t, std::string>& class_names, const ClassTable& classes) {
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  std::string cmd = "cd " + shellQuote(g.dir) + " && " + shellQuote(self) + " run " + shellQuote(g.base) + " --quiet --out " + shellQuote(out_dir);
  for (const auto& s : rec.set) cmd += " --set " + shellQuote(s);
  for (const auto& s : var.set) cmd += " --set " + shellQuote(s);
  if (!g.label_classes.empty()) cmd += " --set transfer.write_labelled=true";
  cmd += " > " + shellQuote(out_dir + "/run.log") + " 2>&1";
  fs::create_directories(out_dir);
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = std::system(cmd.c_str());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  nlohmann::json r = {{"recording", rec.name}, {"variant", var.name}, {"wall_s", wall}};
  if (rc != 0) {
    r["error"] = "semesh run failed (exit " + std::to_string(WIFEXITED(rc) ? WEXITSTATUS(rc) : rc) + "), see " + out_dir + "/run.log";
    return r;
  }
  const nlohmann::json report = nlohmann::json::parse(readWholeFile(out_dir + "/report.json"));
  for (const char* stage : {"integrator", "uncertainty"})
    if (report["stage_ms_per_scan"].contains(stage)) r[std::string(stage) + "_ms"] = report["stage_ms_per_scan"][stage]["median_ms"];
  // The mesher's whole time: without an observer it meshes once after the last scan, so
  // it has no per-scan figure.
  if (report["stage_seconds"].contains("mesher")) r["mesher_s"] = report["stage_seconds"]["mesher"];
  const std::string mesh = out_dir + "/mesh.ply";
  if (!fs::exists(mesh)) {
    r["error"] = "the run wrote no mesh.ply (does the base pipeline have a mesher and a ply exporter?)";
    return r;
  }
  // With a ground-truth trajectory the run's frame (its odometry's) is brought into the
  // ground truth's by the trajectory alignment before the mesh is compared, as
  // scripts/demo.sh does with `eval mesh --align`.
  eval::MeshEvalOptions mesh_options = g.eval;
  if (!rec.gt_trajectory.empty()) {
    const auto t = eval::evaluateTrajectory(readTumTrajectory(out_dir + "/trajectory.tum"), readTumTrajectory(rec.gt_trajectory), {});
    r["ate_rmse_m"] = t.ate_rmse;
    mesh_options.initial = t.alignment.matrix();
  }
  const SemanticMesh reconstruction = readSemanticMeshPly(mesh);
  const eval::MeshEvalResult m = evaluateMesh(reconstruction, gt.points, mesh_options, gt.mesh ? &*gt.mesh : nullptr);
  r["mesh"] = m.toJson(class_names);
  if (gt.panoptic) {
    // As `semesh eval panoptic` with its defaults (400 samples per m^2, 0.1 m).
    const eval::PanopticOptions defaults;
    const eval::LabelledSurfaceSamples faces = eval::sampleFaces(reconstruction, 400, 1);
    const eval::PanopticResult p = eval::evaluatePanoptic(eval::panopticSamples(faces, *gt.panoptic, mesh_options.initial, 0.1), classes, defaults);
    r["panoptic"] = {{"pq", p.pq}, {"pq_thing", p.pq_thing}, {"pq_stuff", p.pq_stuff}, {"objects_whole", p.objects_whole},
                     {"instances_per_object", p.instances_per_object}};
  }
  if (!g.label_classes.empty()) {
    // As `semesh eval labels`, once on the transfer's labels and once on the map's (--map).
    const eval::MapLabels map(reconstruction, readTumTrajectory(out_dir + "/trajectory.tum"), gt.T_I_L, 0.1f);
    r["labels"] = {{"transfer", labelFigures(eval::evaluateLabels(out_dir + "/labelled", rec.gt_labels), classes, g.label_classes)},
                   {"map", labelFigures(eval::evaluateLabels(out_dir + "/labelled", rec.gt_labels, 0, 0, &map), classes, g.label_classes)}};
  }
  if (g.pictures) {
    std::lock_guard<std::mutex> lock(g_render_mutex);
    r["pictures"] = writeEvalPictures(reconstruction, m, g.eval.tau, classes, out_dir + "/eval", g.pictures_camera);
  }
  return r;
}

double metric(const nlohmann::json& r, double tau, const char* key) {
  for (const auto& t : r["mesh"]["thresholds"])
    if (std::abs(t["tau_m"].get<double>() - tau) < 1e-9) return t[key].get<double>();
  return NAN;
}

void writeOutputs(const Grid& g, const std::string& out, const std::vector<nlohmann::json>& results) {
  AtomicFile csv_file(out + "/results.csv", false);
  std::ostream& csv = csv_file.stream();
  csv << "recording,variant,acc_rmse_cm,acc_percent,comp_percent,f1_percent";
  for (double t : g.eval.thresholds) csv << ",f1_at_" << t << ",acc_at_" << t << ",comp_at_" << t;
  csv << ",integrator_ms,uncertainty_ms,mesher_s,wall_s,ate_rmse_m,pq,pq_thing,pq_stuff,objects_whole,instances_per_object";
  for (const char* side : {"labels", "map_labels"}) {
    csv << ',' << side << "_precision," << side << "_coverage";
    for (const auto& c : g.label_classes) csv << ',' << side << '_' << c << "_precision," << side << '_' << c << "_recall";
  }
  csv << ",error\n";
  std::ostringstream md;
  md << "# Ablation: " << fs::path(g.file).filename().string() << "\n\nBase `" << fs::path(g.base).filename().string() << "`; accuracy is the inlier RMSE at tau = "
     << g.eval.tau << " m, completeness and F1 in % at tau (and F1 at each threshold); integrator ms is the median per scan, mesher s the whole run's meshing.\n";
  for (const Named& rec : g.recordings) {
    md << "\n## " << rec.name << "\n\n"
       << (rec.gt_trajectory.empty()
               ? "Each mesh is compared as it is, in its run's odometry frame (no `gt_trajectory` for this recording: with "
                 "poses of the pipeline's own odometry, give it, or the scores are of two frames, not of the mesh).\n\n"
               : "Each mesh is carried into the ground truth's frame by its own run's trajectory alignment (`gt_trajectory`).\n\n")
       << "| Method | Acc. (cm) | Comp. (%) | F1 (%) |";
    for (double t : g.eval.thresholds) md << " F1 @" << t << " |";
    md << " integrator ms | mesher s | wall s |\n|---|---|---|---|";
    for (std::size_t k = 0; k < g.eval.thresholds.size(); ++k) md << "---|";
    md << "---|---|---|\n";
    std::vector<Series> f1_series;
    std::vector<std::string> bar_labels;
    std::vector<double> bar_values;
    const double bar_tau = g.eval.thresholds.size() > 1 ? g.eval.thresholds[1] : g.eval.tau;
    for (const auto& r : results) {
      if (r["recording"] != rec.name) continue;
      const std::string err = r.value("error", "");
      char line[512];
      const auto at_tau = err.empty() ? r["mesh"]["at_tau"] : nlohmann::json::object();
      const double acc = err.empty() ? 100 * at_tau["acc_rmse_m"].get<double>() : NAN, comp = err.empty() ? at_tau["comp_percent"].get<double>() : NAN,
                   f1 = err.empty() ? at_tau["f1_percent"].get<double>() : NAN;
      csv << rec.name << ',' << r["variant"].get<std::string>() << ',' << acc << ',' << (err.empty() ? at_tau["acc_percent"].get<double>() : NAN) << ','
          << comp << ',' << f1;
      for (double t : g.eval.thresholds)
        csv << ',' << (err.empty() ? metric(r, t, "f1_percent") : NAN) << ',' << (err.empty() ? metric(r, t, "acc_percent") : NAN) << ','
            << (err.empty() ? metric(r, t, "comp_percent") : NAN);
      csv << ',' << r.value("integrator_ms", NAN) << ',' << r.value("uncertainty_ms", NAN) << ',' << r.value("mesher_s", NAN) << ','
          << r.value("wall_s", NAN) << ',' << r.value("ate_rmse_m", NAN);
      for (const char* k : {"pq", "pq_thing", "pq_stuff", "objects_whole", "instances_per_object"})
        csv << ',' << (r.contains("panoptic") ? r["panoptic"][k].get<double>() : NAN);
      for (const char* side : {"transfer", "map"}) {
        const bool has = r.contains("labels");
        csv << ',' << (has ? r["labels"][side]["precision"].get<double>() : NAN) << ',' << (has ? r["labels"][side]["coverage"].get<double>() : NAN);
        for (const auto& c : g.label_classes)
          csv << ',' << (has ? r["labels"][side]["classes"][c]["precision"].get<double>() : NAN) << ','
              << (has ? r["labels"][side]["classes"][c]["recall"].get<double>() : NAN);
      }
      csv << ',' << '"' << err << '"' << "\n";
      std::snprintf(line, sizeof line, "| %s | %.2f | %.2f | %.2f |", r["variant"].get<std::string>().c_str(), acc, comp, f1);
      md << line;
      Series s{r["variant"].get<std::string>(), {}};
      for (double t : g.eval.thresholds) {
        const double v = err.empty() ? metric(r, t, "f1_percent") : NAN;
        s.y.push_back(v);
        std::snprintf(line, sizeof line, " %.2f |", v);
        md << line;
      }
      std::snprintf(line, sizeof line, " %.2f | %.2f | %.1f |%s\n", r.value("integrator_ms", NAN), r.value("mesher_s", NAN), r.value("wall_s", NAN),
                    err.empty() ? "" : (" failed: " + err).c_str());
      md << line;
      if (err.empty()) {
        f1_series.push_back(s);
        bar_labels.push_back(s.name);
        bar_values.push_back(metric(r, bar_tau, "f1_percent"));
      }
    }
    if (!f1_series.empty()) {
      plotLines(out + "/f1_vs_threshold_" + rec.name + ".png", rec.name + ": F1 against the threshold", "threshold [m]", "F1 [%]",
                g.eval.thresholds, f1_series);
      char title[128];
      std::snprintf(title, sizeof title, "%s: F1 at %.2f m", rec.name.c_str(), bar_tau);
      plotDots(out + "/f1_variants_" + rec.name + ".png", title, "F1 [%]", bar_labels, bar_values);
      md << "\n![F1 against the threshold](f1_vs_threshold_" << rec.name << ".png)\n![F1 per variant](f1_variants_" << rec.name << ".png)\n";
    }
    if (g.panoptic) {
      md << "\n| " << rec.name << " | PQ | PQ things | PQ stuff | objects whole (%) | instances per object |\n|---|---|---|---|---|---|\n";
      for (const auto& r : results) {
        if (r["recording"] != rec.name || !r.contains("panoptic")) continue;
        const auto& p = r["panoptic"];
        char line[256];
        std::snprintf(line, sizeof line, "| %s | %.3f | %.3f | %.3f | %.1f | %.2f |\n", r["variant"].get<std::string>().c_str(), p["pq"].get<double>(),
                      p["pq_thing"].get<double>(), p["pq_stuff"].get<double>(), 100 * p["objects_whole"].get<double>(),
                      p["instances_per_object"].get<double>());
        md << line;
      }
    }
    if (!g.label_classes.empty()) {
      md << "\n| " << rec.name << " | labels: precision / coverage (%) | map's labels: precision / coverage (%) |";
      for (const auto& c : g.label_classes) md << ' ' << c << ": precision / recall (%) | map's " << c << ": precision / recall (%) |";
      md << "\n|---|---|---|";
      for (std::size_t k = 0; k < g.label_classes.size(); ++k) md << "---|---|";
      md << '\n';
      for (const auto& r : results) {
        if (r["recording"] != rec.name || !r.contains("labels")) continue;
        const auto& l = r["labels"];
        char line[256];
        std::snprintf(line, sizeof line, "| %s | %.2f / %.2f | %.2f / %.2f |", r["variant"].get<std::string>().c_str(), 100 * l["transfer"]["precision"].get<double>(),
                      100 * l["transfer"]["coverage"].get<double>(), 100 * l["map"]["precision"].get<double>(), 100 * l["map"]["coverage"].get<double>());
        md << line;
        for (const auto& c : g.label_classes) {
          std::snprintf(line, sizeof line, " %.1f / %.1f | %.1f / %.1f |", 100 * l["transfer"]["classes"][c]["precision"].get<double>(),
                        100 * l["transfer"]["classes"][c]["recall"].get<double>(), 100 * l["map"]["classes"][c]["precision"].get<double>(),
                        100 * l["map"]["classes"][c]["recall"].get<double>());
          md << line;
        }
        md << '\n';
      }
    }
    if (g.pictures) {
      md << "\n| " << rec.name << " | mesh by class | accuracy error (0 .. " << g.eval.tau << " m) |\n|---|---|---|\n";
      for (const auto& r : results) {
        if (r["recording"] != rec.name || !r.contains("pictures")) continue;
        const std::string v = r["variant"].get<std::string>(), at = rec.name + "/" + v + "/eval";
        md << "| " << v << " | ![" << v << " mesh](" << at << "_mesh.png) | ![" << v << " accuracy](" << at << "_accuracy.png) |\n";
      }
    }
  }
  csv_file.commit();
  writeFileAtomically(out + "/results.md", md.str());
}

/// The LiDAR-IMU extrinsic the recording's runs use: the base pipeline with the
/// recording's overrides, read from the grid's folder as the runs are.
Eigen::Isometry3d runsLidarImu(const Grid& g, const Named& rec) {
  const fs::path here = fs::current_path();
  fs::current_path(g.dir);
  PipelineConfig cfg;
  try {
    cfg = loadPipelineConfig(g.base, rec.set);
  } catch (...) {
    fs::current_path(here);
    throw;
  }
  fs::current_path(here);
  if (cfg.lidar_imu_file.empty()) throw ConfigError(SourceLocation{g.file, -1, -1, ""}, "'labels': recording '" + rec.name + "' runs without calibration.lidar_imu");
  return loadCalibration("", fs::absolute(cfg.lidar_imu_file, g.dir).string()).T_I_L;
}

/// --check: every run's pipeline (the base with its recording's and variant's settings) is
/// checked as `validate --skip-inputs` does, read from the grid's folder as the runs are.
int checkGrid(const std::string& grid_file) {
  const Grid g = readGrid(grid_file);
  PluginRegistry registry;
  const fs::path here = fs::current_path();
  fs::current_path(g.dir);
  try {
    for (const Named& r : g.recordings)
      for (const Named& v : g.variants) {
        std::vector<std::string> set = r.set;
        set.insert(set.end(), v.set.begin(), v.set.end());
        checkPipelineConfig(loadPipelineConfig(g.base, set), registry);
      }
  } catch (...) {
    fs::current_path(here);
    throw;
  }
  fs::current_path(here);
  std::printf("%s: ok (%zu recordings x %zu variants; the recordings and other input files were not opened)\n", grid_file.c_str(),
              g.recordings.size(), g.variants.size());
  return kOk;
}

int ablate(const std::string& grid_file, std::string out, int jobs) {
  const Grid g = readGrid(grid_file);
  out = fs::absolute(out).lexically_normal().string();
  fs::create_directories(out);
  if (jobs <= 0) jobs = g.jobs > 0 ? g.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // Class names from the base pipeline's class table (for the per-class metrics).
  std::map<std::uint16_t, std::string> class_names;
  const ClassTable classes = ClassTable::fromSpec(loadPipelineConfig(g.base, {}).classes);
  for (const ClassInfo& c : classes.all()) class_names[c.id] = c.name;
  // One display for all pictures (a private Xvfb on a headless machine), set up before
  // the workers start.
  std::unique_ptr<view::Display> display;
  if (g.pictures) display = view::Display::acquire("ablate pictures", true);
  // Ground truths once, shared read-only by the workers.
  std::map<std::string, GroundTruth> gts;
  for (const Named& r : g.recordings) {
    GroundTruth& gt = gts[r.name];
    gt.points = eval::loadGroundTruth(r.gt, g.eval.samples, g.eval.seed);
    if (g.panoptic) gt.panoptic = eval::loadPanopticGroundTruth(r.gt, 400, 2);
    if (!g.label_classes.empty()) gt.T_I_L = runsLidarImu(g, r);
    if (g.eval.distance == eval::DistanceMode::Surface) {
      gt.mesh = eval::loadGroundTruthMesh(r.gt);
      if (!gt.mesh) throw DataError(r.gt, "eval.distance: surface needs recording '" + r.name + "'s gt to be a mesh (a PLY with faces)");
    }
  }
  struct Task {
    const Named* rec;
    const Named* var;
  };
  std::vector<Task> tasks;
  for (const Named& r : g.recordings)
    for (const Named& v : g.variants) tasks.push_back({&r, &v});
  std::vector<nlohmann::json> results(tasks.size());
  std::atomic<std::size_t> next{0};
  std::atomic<int> reused{0}, ran{0}, failed{0};
  std::mutex print;
  auto worker = [&] {
    for (std::size_t k = next++; k < tasks.size(); k = next++) {
      const Task& t = tasks[k];
      const std::string dir = out + "/" + t.rec->name + "/" + t.var->name;
      const std::string fp = fingerprint(g, *t.rec, *t.var);
      const std::string done = dir + "/ablate_result.json";
      if (fs::exists(done)) {
        const auto old = nlohmann::json::parse(readWholeFile(done), nullptr, false);
        if (!old.is_discarded() && old.value("fingerprint", "") == fp && !old.contains("error")) {
          results[k] = old;
          ++reused;
          std::lock_guard<std::mutex> l(print);
          std::printf("  %s / %s: up to date\n", t.rec->name.c_str(), t.var->name.c_str());
          continue;
        }
      }
      nlohmann::json r;
      try {
        r = runOne(g, *t.rec, *t.var, dir, gts.at(t.rec->name), class_names, classes);
      } catch (const std::exception& e) {
        r = {{"recording", t.rec->name}, {"variant", t.var->name}, {"error", e.what()}};
      }
      r["fingerprint"] = fp;
      writeFileAtomically(done, r.dump(2) + "\n");
      results[k] = r;
      ++ran;
      if (r.contains("error")) ++failed;
      std::lock_guard<std::mutex> l(print);
      if (r.contains("error")) std::printf("  %s / %s: FAILED: %s\n", t.rec->name.c_str(), t.var->name.c_str(), r["error"].get<std::string>().c_str());
      else
        std::printf("  %s / %s: F1 %.2f %% at %.2f m, %.0f s\n", t.rec->name.c_str(), t.var->name.c_str(),
                    r["mesh"]["at_tau"]["f1_percent"].get<double>(), g.eval.tau, r["wall_s"].get<double>());
      std::fflush(stdout);
    }
  };
  std::printf("semesh ablate: %zu runs (%zu recordings x %zu variants), %d at a time -> %s\n", tasks.size(), g.recordings.size(),
              g.variants.size(), jobs, out.c_str());
  std::vector<std::thread> pool;
  for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
  for (auto& th : pool) th.join();
  writeOutputs(g, out, results);
  std::printf("ran %d, reused %d, failed %d; wrote %s/results.md, results.csv and plots\n", ran.load(), reused.load(), failed.load(), out.c_str());
  return failed ? kFailed : kOk;
}

}  // namespace

void addAblateCommand(CLI::App& app, Action& action) {
  struct AblateArgs {
    std::string grid, out = "ablation_out";
    int jobs = 0;
    bool check = false;
  };
  auto a = std::make_shared<AblateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "ablate",
      "run every variant on every recording of the grid (in parallel, each run in its own process and folder\n"
      "DIR/<recording>/<variant>), evaluate the meshes (and trajectories), write DIR/results.csv, DIR/results.md and\n"
      "PNG plots; runs whose configuration did not change since they finished are reused.");
  cmd->footer(kGridHelp);
  cmd->add_option("grid", a->grid, "the grid file")->required()->type_name("GRID.yaml");
  cmd->add_option("--out", a->out, "output folder")->capture_default_str()->type_name("DIR");
  cmd->add_option("--jobs", a->jobs, "runs at once (0: the grid's jobs, else one per core)")->check(wholeIn(0, 1024))->capture_default_str();
  cmd->add_flag("--check", a->check,
                "only check every run's pipeline (stages, plugins, parameters, as validate --skip-inputs); run nothing");
  cmd->callback([&action, a] { action = [a] { return a->check ? checkGrid(a->grid) : ablate(a->grid, a->out, a->jobs); }; });
}

}  // namespace semesh::cli
