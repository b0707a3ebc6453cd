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

#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "ablate_grid.hpp"
#include "slurm_jobs.hpp"
#include "ablation_plots.hpp"
#include "child_run.hpp"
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

/// Off-screen rendering is serialised: one VTK window at a time in this process.
std::mutex g_render_mutex;

/// A recording's ground truth, loaded once: its points (or mesh samples), and the mesh
/// itself when it is one (surface distances need it).
struct GroundTruth {
  std::vector<eval::SamplePoint> points;
  std::optional<SemanticMesh> mesh;
  std::vector<eval::SamplePoint> observed;  ///< the recording's gt_observed: what the sensor hit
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
  std::vector<std::string> sets = rec.set;
  sets.insert(sets.end(), var.set.begin(), var.set.end());
  if (!g.label_classes.empty()) sets.push_back("transfer.write_labelled=true");
  const ChildRun run = runPipelineChild(g.dir, g.base, out_dir, sets);
  nlohmann::json r = {{"recording", rec.name}, {"variant", var.name}, {"wall_s", run.wall_s}};
  if (run.exit_code != 0) {
    r["error"] = "semesh run failed (exit " + std::to_string(run.exit_code) + "), see " + out_dir + "/run.log";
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
  // ground truth's before the mesh is compared, as scripts/demo.sh does with `eval mesh
  // --align`: by the alignment that uses the poses' orientations too (the ATE's, evo's by
  // positions alone, leaves the roll about a nearly straight path free).
  eval::MeshEvalOptions mesh_options = g.eval;
  if (!gt.observed.empty()) mesh_options.observed_gt = &gt.observed;
  if (!rec.gt_trajectory.empty()) {
    const auto estimate = readTumTrajectory(out_dir + "/trajectory.tum"), truth = readTumTrajectory(rec.gt_trajectory);
    r["ate_rmse_m"] = eval::evaluateTrajectory(estimate, truth, {}).ate_rmse;
    eval::TrajectoryEvalOptions by_poses;
    by_poses.align = eval::Alignment::Poses;
    mesh_options.initial = eval::evaluateTrajectory(estimate, truth, by_poses).alignment.matrix();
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

/// Class names and the class table of the base pipeline (for the per-class metrics).
struct RunContext {
  std::map<std::uint16_t, std::string> class_names;
  ClassTable classes = ClassTable::ade20k();
};

RunContext runContext(const Grid& g) {
  RunContext c;
  c.classes = ClassTable::fromSpec(loadPipelineConfig(g.base, {}).classes);
  for (const ClassInfo& info : c.classes.all()) c.class_names[info.id] = info.name;
  return c;
}

GroundTruth loadTruth(const Grid& g, const Named& r) {
  GroundTruth gt;
  gt.points = eval::loadGroundTruth(r.gt, g.eval.samples, g.eval.seed);
  if (!r.gt_observed.empty()) gt.observed = eval::loadObservedPoints(r.gt_observed);
  if (g.panoptic) gt.panoptic = eval::loadPanopticGroundTruth(r.gt, 400, 2);
  if (!g.label_classes.empty()) gt.T_I_L = runsLidarImu(g, r);
  if (g.eval.distance == eval::DistanceMode::Surface) {
    gt.mesh = eval::loadGroundTruthMesh(r.gt);
    if (!gt.mesh) throw DataError(r.gt, "eval.distance: surface needs recording '" + r.name + "'s gt to be a mesh (a PLY with faces)");
  }
  return gt;
}

std::string resultFile(const std::string& out, const GridTask& t) { return taskDir(out, t) + "/ablate_result.json"; }

/// A task's last result when it ran with the current configuration (its fingerprint), else
/// null: a finished run is reused, a failed one is known as failed.
nlohmann::json currentResult(const Grid& g, const std::string& out, const GridTask& t) {
  const std::string done = resultFile(out, t);
  if (!fs::exists(done)) return nullptr;
  const auto old = nlohmann::json::parse(readWholeFile(done), nullptr, false);
  if (old.is_discarded() || old.value("fingerprint", "") != fingerprint(g, *t.rec, *t.var)) return nullptr;
  return old;
}

/// Runs one task of the grid, unless it finished with this configuration before (then its
/// result is `reused`), and writes its result beside the run.
nlohmann::json runTask(const Grid& g, const std::string& out, const GridTask& t, const GroundTruth& gt, const RunContext& c, bool& reused) {
  const nlohmann::json old = currentResult(g, out, t);
  reused = !old.is_null() && !old.contains("error");
  if (reused) return old;
  nlohmann::json r;
  try {
    r = runOne(g, *t.rec, *t.var, taskDir(out, t), gt, c.class_names, c.classes);
  } catch (const std::exception& e) {
    r = {{"recording", t.rec->name}, {"variant", t.var->name}, {"error", e.what()}};
  }
  r["fingerprint"] = fingerprint(g, *t.rec, *t.var);
  writeFileAtomically(resultFile(out, t), r.dump(2) + "\n");
  return r;
}

void printTaskLine(const Grid& g, const GridTask& t, const nlohmann::json& r, bool reused) {
  if (reused) std::printf("  %s / %s: up to date\n", t.rec->name.c_str(), t.var->name.c_str());
  else if (r.contains("error")) std::printf("  %s / %s: FAILED: %s\n", t.rec->name.c_str(), t.var->name.c_str(), r["error"].get<std::string>().c_str());
  else
    std::printf("  %s / %s: F1 %.2f %% at %.2f m, %.0f s\n", t.rec->name.c_str(), t.var->name.c_str(),
                r["mesh"]["at_tau"]["f1_percent"].get<double>(), g.eval.tau, r["wall_s"].get<double>());
  std::fflush(stdout);
}

int ablate(const std::string& grid_file, std::string out, int jobs) {
  const Grid g = readGrid(grid_file);
  out = fs::absolute(out).lexically_normal().string();
  fs::create_directories(out);
  if (jobs <= 0) jobs = g.jobs > 0 ? g.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const RunContext context = runContext(g);
  // One display for all pictures (a private Xvfb on a headless machine), set up before
  // the workers start.
  std::unique_ptr<view::Display> display;
  if (g.pictures) display = view::Display::acquire("ablate pictures", true);
  // Ground truths once, shared read-only by the workers.
  std::map<std::string, GroundTruth> gts;
  for (const Named& r : g.recordings) gts[r.name] = loadTruth(g, r);
  const std::vector<GridTask> tasks = gridTasks(g);
  std::vector<nlohmann::json> results(tasks.size());
  std::atomic<std::size_t> next{0};
  std::atomic<int> reused_runs{0}, ran{0}, failed{0};
  std::mutex print;
  const InterruptForwarding forwarding;  // Ctrl-C: the runs under way write what they built; no more start
  auto worker = [&] {
    for (std::size_t k = next++; k < tasks.size() && !InterruptForwarding::requested(); k = next++) {
      bool reused = false;
      results[k] = runTask(g, out, tasks[k], gts.at(tasks[k].rec->name), context, reused);
      ++(reused ? reused_runs : ran);
      if (results[k].contains("error")) ++failed;
      std::lock_guard<std::mutex> l(print);
      printTaskLine(g, tasks[k], results[k], reused);
    }
  };
  std::printf("semesh ablate: %zu runs (%zu recordings x %zu variants), %d at a time -> %s\n", tasks.size(), g.recordings.size(),
              g.variants.size(), jobs, out.c_str());
  std::vector<std::thread> pool;
  for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
  for (auto& th : pool) th.join();
  std::size_t not_run = 0;
  for (std::size_t k = 0; k < tasks.size(); ++k)
    if (results[k].is_null()) {
      ++not_run;
      results[k] = {{"recording", tasks[k].rec->name}, {"variant", tasks[k].var->name}, {"error", "not run (the ablation was interrupted)"}};
    }
  writeOutputs(g, out, results);
  std::printf("ran %d, reused %d, failed %d; wrote %s/results.md, results.csv and plots\n", ran.load(), reused_runs.load(), failed.load(), out.c_str());
  if (InterruptForwarding::requested()) {
    std::printf("interrupted: %zu runs not started; the next ablate runs them and the stopped ones\n", not_run);
    return kInterrupted;
  }
  return failed ? kFailed : kOk;
}

/// One Slurm array task: run `index` of the grid, as a local worker would.
int ablateTask(const std::string& grid_file, std::string out, std::size_t index) {
  const Grid g = readGrid(grid_file);
  out = fs::absolute(out).lexically_normal().string();
  const std::vector<GridTask> tasks = gridTasks(g);
  if (index >= tasks.size())
    throw ConfigError(SourceLocation{"--task", -1, -1, ""}, "the grid has " + std::to_string(tasks.size()) + " runs; there is no run " + std::to_string(index));
  std::unique_ptr<view::Display> display;
  if (g.pictures) display = view::Display::acquire("ablate pictures", true);
  bool reused = false;
  const nlohmann::json r = runTask(g, out, tasks[index], loadTruth(g, *tasks[index].rec), runContext(g), reused);
  printTaskLine(g, tasks[index], r, reused);
  return r.contains("error") ? kFailed : kOk;
}

/// The tables and plots from the runs' results as they are on disk (Slurm's collect job).
int ablateCollect(const std::string& grid_file, std::string out) {
  const Grid g = readGrid(grid_file);
  out = fs::absolute(out).lexically_normal().string();
  const std::vector<GridTask> tasks = gridTasks(g);
  std::vector<nlohmann::json> results;
  int failed = 0;
  for (std::size_t k = 0; k < tasks.size(); ++k) {
    nlohmann::json r = currentResult(g, out, tasks[k]);
    if (r.is_null())
      r = {{"recording", tasks[k].rec->name}, {"variant", tasks[k].var->name},
           {"error", "no result: the run did not finish (its log: " + slurmTaskLog(out, k) + ")"}};
    failed += r.contains("error");
    results.push_back(r);
  }
  writeOutputs(g, out, results);
  std::printf("collected %zu runs, %d failed; wrote %s/results.md, results.csv and plots\n", tasks.size(), failed, out.c_str());
  return failed ? kFailed : kOk;
}

/// `--executor slurm`: the runs that are not done go to Slurm as one job array, followed
/// by a collect job; failed runs only with --resubmit-failed (and then only they).
int ablateOnSlurm(const std::string& grid_file, std::string out, const SlurmOptions& options, bool resubmit_failed) {
  const Grid g = readGrid(grid_file);
  out = fs::absolute(out).lexically_normal().string();
  fs::create_directories(out);
  const std::vector<GridTask> tasks = gridTasks(g);
  const nlohmann::json previous = readSlurmSubmission(out);
  std::vector<SlurmTask> specs;
  std::vector<std::size_t> submit;
  std::size_t done = 0, failed = 0;
  for (std::size_t k = 0; k < tasks.size(); ++k) {
    specs.push_back({k, tasks[k].rec->name, tasks[k].var->name, taskDir(out, tasks[k]), resultFile(out, tasks[k]),
                     fingerprint(g, *tasks[k].rec, *tasks[k].var)});
    const nlohmann::json r = currentResult(g, out, tasks[k]);
    const bool is_done = !r.is_null() && !r.contains("error"), is_failed = !r.is_null() && r.contains("error");
    done += is_done;
    failed += is_failed;
    if (is_failed && !resubmit_failed) {
      std::printf("  %s / %s: failed in job %s: %s\n%s", tasks[k].rec->name.c_str(), tasks[k].var->name.c_str(),
                  submittedJob(previous, k).c_str(), r["error"].get<std::string>().c_str(), tailOfFile(failureLog(out, specs.back()), 5).c_str());
    }
    if (resubmit_failed ? is_failed : r.is_null()) submit.push_back(k);
  }
  if (failed && !resubmit_failed) std::printf("%zu failed runs are not submitted again; --resubmit-failed submits them\n", failed);
  if (submit.empty()) {
    std::printf("nothing to submit: %zu of %zu runs are done%s\n", done, tasks.size(), failed ? "" : "; collecting here");
    return failed ? kFailed : ablateCollect(grid_file, out);
  }
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  const std::string grid = fs::absolute(grid_file).lexically_normal().string();
  const std::string common = shellQuote(self) + " ablate " + shellQuote(grid) + " --out " + shellQuote(out);
  const SlurmSubmission sub =
      submitToSlurm(out, {"ablate", grid}, specs, submit, common + " --task \"$SLURM_ARRAY_TASK_ID\"", common + " --collect", options);
  if (options.dry_run) return kOk;
  std::printf("submitted %zu of %zu runs as job array %s (%zu done already), collect job %s after it; scripts and logs in %s/slurm;\n"
              "  semesh ablate --status %s\n",
              submit.size(), tasks.size(), sub.array_job.c_str(), done, sub.collect_job.c_str(), out.c_str(), out.c_str());
  return kOk;
}

}  // namespace

void addAblateCommand(CLI::App& app, Action& action) {
  struct AblateArgs {
    std::string grid, out = "ablation_out";
    int jobs = 0;
    bool check = false;
    ExecutorArgs run;
  };
  auto a = std::make_shared<AblateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "ablate",
      "run every variant on every recording of the grid (in parallel, each run in its own process and folder\n"
      "DIR/<recording>/<variant>), evaluate the meshes (and trajectories), write DIR/results.csv, DIR/results.md and\n"
      "PNG plots; runs whose configuration did not change since they finished are reused. --executor slurm hands the\n"
      "runs to Slurm as one job array and the tables to a collect job after it (docs/cluster.md).");
  cmd->footer(kGridHelp);
  cmd->add_option("grid", a->grid, "the grid file")->type_name("GRID.yaml");
  cmd->add_option("--out", a->out, "output folder")->capture_default_str()->type_name("DIR");
  cmd->add_option("--jobs", a->jobs, "local: runs at once (0: the grid's jobs, else one per core)")->check(wholeIn(0, 1024))->capture_default_str();
  cmd->add_flag("--check", a->check,
                "only check every run's pipeline (stages, plugins, parameters, as validate --skip-inputs); run nothing");
  addExecutorOptions(*cmd, a->run, "the grid");
  cmd->callback([&action, a] {
    action = [a] {
      if (!a->run.status.empty()) return printSlurmStatus(fs::absolute(a->run.status).lexically_normal().string(), "results.md");
      if (a->grid.empty()) throw CLI::RequiredError("grid");
      if (a->check) return checkGrid(a->grid);
      if (a->run.task >= 0) return ablateTask(a->grid, a->out, static_cast<std::size_t>(a->run.task));
      if (a->run.collect) return ablateCollect(a->grid, a->out);
      if (a->run.executor == "slurm") return ablateOnSlurm(a->grid, a->out, a->run.slurm, a->run.resubmit_failed);
      return ablate(a->grid, a->out, a->jobs);
    };
  });
}

}  // namespace semesh::cli
