// `semesh bench pipeline`: the whole pipeline as a user runs it, on simulated recordings,
// each run in its own process (so that memory and CPU time are the run's own), with the
// real-time factor, CPU seconds per stage, busy and idle time per thread and the busiest
// thread, which bounds the wall time. `semesh bench export`: each exporter's MB/s on one
// mesh.
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <thread>

#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "semesh/bench/bench_support.hpp"
#include "semesh/mesh.hpp"
#include "semesh/report.hpp"
#include "semesh/sim/simulator.hpp"
#include "semesh/util/atomic_file.hpp"
#include "semesh/voxel_block_map.hpp"

namespace semesh::cli {

namespace {

namespace fs = boost::filesystem;

struct PipelineBenchArgs {
  std::string beams = "32,64";
  double duration_s = 20;
  std::uint64_t seed = 11;
  int runs = 3;
  std::string pipeline = "configs/demo.yaml";
  std::string work = "build/bench/pipeline";
  std::vector<std::string> extra;
  std::string json_path;
};

/// The simulated hall for `beams`, made once and reused while its options stay the same.
std::string simulatedRecording(const PipelineBenchArgs& a, int beams) {
  std::ostringstream name;
  name << "hall_" << beams << "x1024_" << a.duration_s << "s_seed" << a.seed;
  const std::string dir = (fs::path(a.work) / name.str()).string();
  if (fs::exists(fs::path(dir) / "recording.json")) return dir;
  sim::SimOptions o;
  o.out_dir = dir;
  o.scene = "hall";
  o.seed = a.seed;
  o.duration_s = a.duration_s;
  o.lidar.beams = beams;
  std::printf("simulating %s ...\n", dir.c_str());
  std::fflush(stdout);
  sim::runSimulation(o);
  return dir;
}

/// Which thread a top-level stage runs on (docs/architecture.md, "Threads").
std::string threadOf(const std::string& stage, bool map_thread) {
  static const std::set<std::string> reader{"source", "masks", "filters.prepare"};
  static const std::set<std::string> map{"integrator", "uncertainty", "mesher", "observers", "map_save"};
  if (reader.count(stage)) return "reader";
  if (map_thread && map.count(stage)) return "map";
  return "main";
}

struct PipelineRunFigures {
  nlohmann::json report;
  double wall_s = 0;
};

int benchPipeline(const PipelineBenchArgs& a) {
  if (!fs::exists(a.pipeline)) {
    std::fprintf(stderr, "semesh bench pipeline: no pipeline file '%s' (run it from the source folder or give --pipeline)\n",
                 a.pipeline.c_str());
    return kUsage;
  }
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  nlohmann::json results = nlohmann::json::array();
  for (const std::string& b : splitList(a.beams)) {
    const int beams = std::stoi(b);
    const std::string rec = simulatedRecording(a, beams);
    std::vector<PipelineRunFigures> runs;
    for (int r = 0; r < a.runs; ++r) {
      const std::string out = (fs::path(a.work) / ("run_" + b + "_" + std::to_string(r))).string();
      fs::remove_all(out);
      std::string cmd = shellQuote(self) + " run " + shellQuote(a.pipeline) + " --quiet --out " + shellQuote(out);
      for (const std::string& s : {"source.path=" + rec + "/recording.bag", "masks.path=" + rec + "/masks",
                                   "calibration.camchain=" + rec + "/camchain.yaml", "calibration.lidar_imu=" + rec + "/lidar_imu.yaml"})
        cmd += " --set " + shellQuote(s);
      for (const std::string& s : a.extra) cmd += " --set " + shellQuote(s);
      fs::create_directories(out);
      cmd += " > " + shellQuote(out + "/run.log") + " 2>&1";
      const int rc = std::system(cmd.c_str());
      if (rc != 0) {
        std::fprintf(stderr, "semesh bench pipeline: the run failed (exit %d), see %s/run.log\n", WIFEXITED(rc) ? WEXITSTATUS(rc) : rc,
                     out.c_str());
        return kFailed;
      }
      PipelineRunFigures f;
      f.report = nlohmann::json::parse(readWholeFile(out + "/report.json"));
      f.wall_s = f.report["wall_seconds"].get<double>();
      runs.push_back(std::move(f));
    }
    std::vector<std::size_t> order(runs.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return runs[x].wall_s < runs[y].wall_s; });
    const nlohmann::json& rep = runs[order[order.size() / 2]].report;
    const double wall = rep["wall_seconds"].get<double>(), recording = rep["recording_seconds"].get<double>();
    const nlohmann::json& th = rep["threads"];
    const double process_cpu = th["process_cpu_s"].get<double>();
    const bool map_thread = th["map"]["cpu_s"].get<double>() > 0;

    std::printf("\n%d beams x 1024, %.1f s recording (%d scans used), %s, median of %d runs\n", beams, recording, rep["scans"].get<int>(),
                a.pipeline.c_str(), a.runs);
    std::printf("  real-time factor   %.2fx (wall %.2f s; runs:", recording / wall, wall);
    for (std::size_t i : order) std::printf(" %.2f", runs[i].wall_s);
    std::printf(" s)\n");
    std::printf("  CPU                %.2f s: %.2f of %u cores busy on average\n", process_cpu, process_cpu / wall, cores);
    std::printf("  peak RSS           %.0f MiB; %lld page faults; malloc: %s\n", rep["peak_rss_bytes"].get<double>() / (1024.0 * 1024.0),
                static_cast<long long>(rep.value("page_faults", std::int64_t{0})), rep.value("malloc", std::string("?")).c_str());
    std::printf("  threads            busy s / idle s\n");
    std::string busiest;
    double busiest_cpu = -1;
    for (const char* t : {"main", "map", "reader"}) {
      const double cpu = th[t]["cpu_s"].get<double>();
      std::printf("    %-16s %6.2f / %6.2f\n", t, cpu, th[t]["idle_s"].get<double>());
      if (cpu > busiest_cpu) busiest_cpu = cpu, busiest = t;
    }
    std::printf("    %-16s %6.2f busy (the integrator's and mesher's helpers)\n", "TBB workers", th["workers_cpu_s"].get<double>());
    // Top-level stages (no '.'), largest first, each with its thread.
    std::vector<std::pair<std::string, double>> stages;
    for (const auto& [name, s] : rep["stage_seconds"].items())
      if (name.find('.') == std::string::npos || name == "filters.prepare") stages.emplace_back(name, s.get<double>());
    std::sort(stages.begin(), stages.end(), [](const auto& x, const auto& y) { return x.second > y.second; });
    std::string critical;
    for (const auto& [name, s] : stages)
      if (threadOf(name, map_thread) == busiest && s >= 0.005) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "%s%s %.2f", critical.empty() ? "" : ", ", name.c_str(), s);
        critical += buf;
      }
    std::printf("  critical path      the %s thread (%.2f s busy of %.2f s): %s\n", busiest.c_str(), busiest_cpu, wall, critical.c_str());
    // With the cores nearly all busy, no thread waits on another for long: the run is
    // bound by its total CPU time, and only cheaper stages make it faster.
    const double busy_share = process_cpu / (wall * cores);
    if (busy_share > 0.85)
      std::printf("  bound by           CPU: %.0f %% of %u cores busy; cheaper stages, not more overlap, make it faster\n", 100 * busy_share,
                  cores);
    else
      std::printf("  bound by           the %s thread: %.0f %% of %u cores busy\n", busiest.c_str(), 100 * busy_share, cores);
    std::printf("  stage seconds      (wall time inside each stage, on its thread)\n");
    for (const auto& [name, s] : stages) std::printf("    %-16s %6.2f  %s\n", name.c_str(), s, threadOf(name, map_thread).c_str());
    std::printf("  ms per scan        median / p95\n");
    for (const auto& [name, t] : rep["stage_ms_per_scan"].items())
      std::printf("    %-16s %6.2f / %6.2f\n", name.c_str(), t["median_ms"].get<double>(), t["p95_ms"].get<double>());
    nlohmann::json walls = nlohmann::json::array();
    for (const auto& f : runs) walls.push_back(f.wall_s);
    results.push_back({{"beams", beams}, {"recording_s", recording}, {"scans", rep["scans"]}, {"real_time_factor", recording / wall},
                       {"wall_s", wall}, {"wall_s_runs", walls}, {"process_cpu_s", process_cpu}, {"cores", cores},
                       {"peak_rss_mib", rep["peak_rss_bytes"].get<double>() / (1024.0 * 1024.0)},
                       {"page_faults", rep.value("page_faults", std::int64_t{0})}, {"malloc", rep.value("malloc", std::string())},
                       {"threads", th},
                       {"critical_thread", busiest}, {"cores_busy_share", process_cpu / (wall * cores)},
                       {"stage_seconds", rep["stage_seconds"]},
                       {"stage_ms_per_scan", rep["stage_ms_per_scan"]}});
  }
  if (!a.json_path.empty()) writeFileAtomically(a.json_path, results.dump(2) + "\n");
  return kOk;
}

struct ExportBenchArgs {
  int beams = 64, scans = 100, runs = 3;
  double voxel = 0.05;
  std::string work = "build/bench/export";
  std::string json_path;
};

/// Bytes of the regular files in `dir` (what an exporter wrote there).
std::uintmax_t folderBytes(const std::string& dir) {
  std::uintmax_t n = 0;
  for (fs::recursive_directory_iterator it(dir), end; it != end; ++it)
    if (fs::is_regular_file(it->status())) n += fs::file_size(it->path());
  return n;
}

int benchExport(const ExportBenchArgs& a) {
  const Calibration calibration;
  const ClassTable classes = ClassTable::ade20k();
  const std::string voxel = "voxel_size=" + std::to_string(a.voxel);
  auto integrator_stage = makeBenchStage(StageKind::Integrator, "semantic_tsdf", {voxel}, calibration, classes);
  auto mesher_stage = makeBenchStage(StageKind::Mesher, "marching_cubes", {voxel, "update_every=100000"}, calibration, classes);
  auto* integrator = dynamic_cast<Integrator*>(integrator_stage.get());
  auto* mesher = dynamic_cast<Mesher*>(mesher_stage.get());
  RunReport report;
  integrator->start(report);
  mesher->start(report);
  SemanticMap map(a.voxel);
  BlockIndexSet all;
  for (const BenchScan& s : simulateBenchScans(a.beams, 1024, a.scans, 7)) {
    BlockIndexSet changed;
    integrator->integrate(s.points, s.T_W_L, map, changed);
    all.insert(changed.begin(), changed.end());
  }
  mesher->update(map, all);
  mesher->finish();
  const SemanticMesh& mesh = mesher->mesh();
  std::vector<StampedPose> trajectory;
  std::printf("mesh of %d scans of %d beams at %.3f m: %zu vertices, %zu triangles; best of %d writes each\n", a.scans, a.beams,
              a.voxel, mesh.vertices.size(), mesh.faces.size(), a.runs);
  std::printf("%-22s %10s %10s %10s\n", "exporter", "MB", "seconds", "MB/s");
  struct Case {
    std::string name, plugin;
    std::vector<std::string> set;
  };
  const std::vector<Case> cases = {{"ply", "ply", {}}, {"usd (.usda)", "usd", {}}, {"usd (.usda + .usdz)", "usd", {"usdz=true"}},
                                   {"obj (+ .mtl)", "obj", {}}};
  nlohmann::json rows = nlohmann::json::array();
  for (std::size_t ci = 0; ci < cases.size(); ++ci) {
    const Case& c = cases[ci];
    double best = 1e30;
    std::uintmax_t bytes = 0;
    for (int r = 0; r < a.runs; ++r) {
      const std::string dir = (fs::path(a.work) / ("case" + std::to_string(ci))).string();
      fs::remove_all(dir);
      fs::create_directories(dir);
      auto stage = makeBenchStage(StageKind::Exporter, c.plugin, c.set, calibration, classes);
      auto* exporter = dynamic_cast<Exporter*>(stage.get());
      RunReport r_report;
      exporter->start(r_report);
      exporter->prepare(dir);
      ExportInput in;
      in.mesh = &mesh;
      in.map = &map;
      in.trajectory = &trajectory;
      in.out_dir = dir;
      const auto t0 = std::chrono::steady_clock::now();
      exporter->write(in);
      best = std::min(best, secondsSince(t0));
      bytes = folderBytes(dir);
    }
    const double mb = static_cast<double>(bytes) / 1e6;
    std::printf("%-22s %10.1f %10.3f %10.1f\n", c.name.c_str(), mb, best, mb / best);
    rows.push_back({{"exporter", c.name}, {"mb", mb}, {"seconds", best}, {"mb_per_s", mb / best}});
  }
  if (!a.json_path.empty())
    writeFileAtomically(a.json_path, nlohmann::json{{"vertices", mesh.vertices.size()}, {"faces", mesh.faces.size()}, {"exporters", rows}}.dump(2) + "\n");
  return kOk;
}

}  // namespace

void addBenchPipelineCommands(CLI::App& bench, Action& action) {
  auto p = std::make_shared<PipelineBenchArgs>();
  CLI::App* pipeline = bench.add_subcommand(
      "pipeline",
      "runs a pipeline (the demo's by default) on simulated 20 s halls, each run in its own process, and prints the\n"
      "real-time factor, CPU seconds per stage, busy and idle time per thread and the critical path (the busiest thread)");
  pipeline->add_option("--beams", p->beams, "LiDAR beams, one recording each")->capture_default_str();
  pipeline->add_option("--duration", p->duration_s, "recording length in seconds")->check(finiteIn(1, 3600))->capture_default_str();
  pipeline->add_option("--seed", p->seed, "the simulator's seed")->check(wholeIn(0, 1e15))->capture_default_str();
  pipeline->add_option("--runs", p->runs, "runs per recording (the median is shown)")->check(wholeIn(1, 100))->capture_default_str();
  pipeline->add_option("--pipeline", p->pipeline, "the pipeline; it reads the recording through source.path, masks.path, "
                                                  "calibration.camchain and calibration.lidar_imu")
      ->capture_default_str();
  pipeline->add_option("--work", p->work, "folder for the recordings (kept and reused) and the runs")->capture_default_str();
  addSetOption(*pipeline, p->extra, "override a stage's parameter in every run (repeatable)");
  pipeline->add_option("--json", p->json_path, "also write the results as JSON")->type_name("FILE");
  pipeline->callback([&action, p] {
    for (const std::string& b : splitList(p->beams))
      if (b != "16" && b != "32" && b != "64") throw CLI::ValidationError("--beams", "'" + b + "' is not one of 16, 32, 64");
    action = [p] { return benchPipeline(*p); };
  });

  auto e = std::make_shared<ExportBenchArgs>();
  CLI::App* exp = bench.add_subcommand(
      "export", "meshes simulator scans once and writes the mesh with each exporter: MB written, seconds (best of --runs), MB/s");
  exp->add_option("--beams", e->beams, "LiDAR beams")->check(CLI::IsMember({16, 32, 64}))->capture_default_str();
  exp->add_option("--scans", e->scans, "scans integrated into the mesh")->check(wholeIn(1, 100000))->capture_default_str();
  exp->add_option("--voxel", e->voxel, "voxel size in metres")->check(finiteIn(0.01, 10))->capture_default_str();
  exp->add_option("--runs", e->runs, "writes per exporter (the best is shown)")->check(wholeIn(1, 100))->capture_default_str();
  exp->add_option("--work", e->work, "folder the exporters write to")->capture_default_str();
  exp->add_option("--json", e->json_path, "also write the results as JSON")->type_name("FILE");
  exp->callback([&action, e] { action = [e] { return benchExport(*e); }; });
}

}  // namespace semesh::cli
