// `semesh bench`: throughput and memory of the hot stages on simulator data.
#include <algorithm>
#include <memory>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>

#include <nlohmann/json.hpp>

#include "semesh/host/uncertainty_feed.hpp"
#include "semesh/bench/bench_support.hpp"
#include "commands.hpp"
#include "semesh/util/atomic_file.hpp"
#include "semesh/mesh.hpp"
#include "semesh/report.hpp"
#include "semesh/voxel_block_map.hpp"

namespace semesh::cli {

namespace {

struct IntegrateArgs {
  std::string beams = "32,64", voxels = "0.05,0.1", strategies = "simple,merged,fast", semantics = "on,off", fine_level = "off";
  std::vector<std::string> extra;
  int columns = 1024, scans = 30, threads = 0;
  bool phases = false;
  std::string json_path;
};

/// Each item of a comma-separated list is one of `allowed`.
CLI::Validator listOf(std::vector<std::string> allowed) {
  std::string names;
  for (const std::string& a : allowed) names += (names.empty() ? "" : ", ") + a;
  return CLI::Validator(
      [allowed, names](std::string& text) {
        for (const std::string& item : splitList(text))
          if (std::find(allowed.begin(), allowed.end(), item) == allowed.end()) return "'" + item + "' is not one of " + names;
        return std::string();
      },
      "LIST of " + names);
}

struct IntegrateRow {
  int beams = 0;
  double voxel = 0;
  bool semantics = false, fine_level = false;
  std::string strategy;
  TimingStats t;
  double points_per_scan = 0, updates_per_point = 0;
  std::size_t blocks = 0, fine_blocks = 0;
  double map_mib = 0, peak_rss_mib = 0;
};

int benchIntegrate(const IntegrateArgs& a) {
  const std::vector<std::string> beams = splitList(a.beams), voxels = splitList(a.voxels), strategies = splitList(a.strategies),
                                 semantics = splitList(a.semantics), fine_levels = splitList(a.fine_level);
  const std::vector<std::string>& extra = a.extra;
  const int columns = a.columns, scans = a.scans, threads = a.threads;
  const bool phases = a.phases;
  const std::string& json_path = a.json_path;
  const Calibration calibration;
  const ClassTable classes = ClassTable::ade20k();
  std::vector<IntegrateRow> rows;
  std::printf("%5s %6s %4s %4s %7s %9s %9s %11s %9s %8s %8s %8s %9s\n", "beams", "voxel", "sem", "fine", "strategy", "median_ms",
              "p95_ms", "Mpoints/s", "upd/point", "blocks", "fine_blk", "map_MiB", "peak_MiB");
  for (const std::string& b : beams) {
    const std::vector<BenchScan> data = simulateBenchScans(std::stoi(b), columns, scans, 7);
    double points = 0;
    for (const BenchScan& s : data) points += static_cast<double>(s.points.size());
    points /= static_cast<double>(data.size());
    for (const std::string& vs : voxels)
      for (const std::string& sem : semantics)
        for (const std::string& fine : fine_levels)
        for (const std::string& strategy : strategies) {
          if (fine == "on" && sem != "on") continue;  // the labels decide where the finer level is
          std::vector<std::string> set = {"voxel_size=" + vs, "semantics=" + std::string(sem == "on" ? "true" : "false"),
                                          "strategy=" + strategy, "threads=" + std::to_string(threads),
                                          "fine_level=" + std::string(fine == "on" ? "true" : "false")};
          set.insert(set.end(), extra.begin(), extra.end());
          std::unique_ptr<Stage> stage = makeBenchStage(StageKind::Integrator, "semantic_tsdf", set, calibration, classes);
          auto* integrator = dynamic_cast<Integrator*>(stage.get());
          RunReport report;
          integrator->start(report);
          SemanticMap map(std::stod(vs));
          BlockIndexSet changed;
          std::vector<double> seconds;
          for (const BenchScan& s : data) {
            changed.clear();
            const auto t0 = std::chrono::steady_clock::now();
            integrator->integrate(s.points, s.T_W_L, map, changed);
            seconds.push_back(secondsSince(t0));
          }
          IntegrateRow row;
          row.beams = std::stoi(b);
          row.voxel = std::stod(vs);
          row.semantics = sem == "on";
          row.fine_level = fine == "on";
          row.strategy = strategy;
          row.t = timingStats(seconds);
          row.points_per_scan = points;
          row.updates_per_point = static_cast<double>(report.counter("integrator.voxel_updates")) /
                                  std::max<double>(1.0, static_cast<double>(report.counter("integrator.points_integrated")));
          row.blocks = map.blockCount();
          row.fine_blocks = map.fine() ? map.fine()->blockCount() : 0;
          row.map_mib = static_cast<double>((row.blocks + row.fine_blocks) * sizeof(SemanticMap::Block)) / (1024.0 * 1024.0);
          row.peak_rss_mib = static_cast<double>(peakRssBytes()) / (1024.0 * 1024.0);
          std::printf("%5d %6.3f %4s %4s %7s %9.2f %9.2f %11.2f %9.2f %8zu %8zu %8.1f %9.1f\n", row.beams, row.voxel, sem.c_str(),
                      fine.c_str(), strategy.c_str(), row.t.median_ms, row.t.p95_ms, points / (row.t.median_ms * 1e3),
                      row.updates_per_point, row.blocks, row.fine_blocks, row.map_mib, row.peak_rss_mib);
          if (phases) {
            std::printf("      phases, mean ms per scan:");
            for (const auto& [name, total] : report.stageTimes())
              if (name.rfind("integrator.", 0) == 0) std::printf(" %s %.2f", name.c_str() + 11, 1e3 * total / static_cast<double>(data.size()));
            std::printf("\n");
          }
          std::fflush(stdout);
          rows.push_back(row);
        }
  }
  std::printf("bytes per voxel: %zu (block of %d voxels: %zu bytes)\n", sizeof(SemanticVoxel), SemanticMap::Block::kVoxels,
              sizeof(SemanticMap::Block));
  if (!json_path.empty()) {
    nlohmann::json j = nlohmann::json::array();
    for (const IntegrateRow& r : rows)
      j.push_back({{"beams", r.beams}, {"voxel_size", r.voxel}, {"semantics", r.semantics}, {"fine_level", r.fine_level},
                   {"fine_blocks", r.fine_blocks}, {"strategy", r.strategy},
                   {"median_ms", r.t.median_ms}, {"p95_ms", r.t.p95_ms}, {"max_ms", r.t.max_ms}, {"points_per_scan", r.points_per_scan},
                   {"voxel_updates_per_point", r.updates_per_point}, {"blocks", r.blocks}, {"map_mib", r.map_mib},
                   {"bytes_per_voxel", sizeof(SemanticVoxel)}, {"peak_rss_mib", r.peak_rss_mib}});
    writeFileAtomically(json_path, j.dump(2) + "\n");
  }
  return kOk;
}

/// The options of the benchmarks that run one configuration (mesh, uncertainty).
struct SingleRunOptions {
  int beams, scans, threads;
  double voxel;
  std::vector<std::string> extra;  ///< --set overrides of the measured stage
  std::string json_path;
};

/// The options of `semesh bench mesh` and `bench uncertainty`, over their defaults.
void addSingleRunOptions(CLI::App& cmd, SingleRunOptions& o, const std::string& stage) {
  cmd.add_option("--beams", o.beams, "LiDAR beams")->check(CLI::IsMember({16, 32, 64}))->capture_default_str();
  cmd.add_option("--voxel", o.voxel, "voxel size in metres")->check(finiteIn(0.01, 10))->capture_default_str();
  cmd.add_option("--scans", o.scans, "scans")->check(wholeIn(1, 100000))->capture_default_str();
  cmd.add_option("--threads", o.threads, "threads for both stages, 0 = all cores")->check(wholeIn(0, 1024))->capture_default_str();
  addSetOption(cmd, o.extra, "a " + stage + " parameter (repeatable)");
  cmd.add_option("--json", o.json_path, "also write the results as JSON")->type_name("FILE");
}

/// What the single-run benchmarks share: simulated scans, the semantic_tsdf integrator
/// they are fed to, and the measured stage after it (with the --set overrides), both
/// started on one report. Not copyable: the stages keep references to its members.
struct IntegratorThenStage {
  IntegratorThenStage(const SingleRunOptions& o, StageKind kind, const std::string& plugin)
      : data(simulateBenchScans(o.beams, 1024, o.scans, 7)),
        integrator_stage(makeBenchStage(StageKind::Integrator, "semantic_tsdf", integratorOverrides(o), calibration, classes)),
        stage(makeBenchStage(kind, plugin, stageOverrides(o), calibration, classes)),
        integrator(dynamic_cast<Integrator*>(integrator_stage.get())) {
    integrator->start(report);
    stage->start(report);
  }
  IntegratorThenStage(const IntegratorThenStage&) = delete;
  IntegratorThenStage& operator=(const IntegratorThenStage&) = delete;

  static std::vector<std::string> integratorOverrides(const SingleRunOptions& o) {
    return {"voxel_size=" + std::to_string(o.voxel), "threads=" + std::to_string(o.threads)};
  }
  static std::vector<std::string> stageOverrides(const SingleRunOptions& o) {
    std::vector<std::string> set = {"voxel_size=" + std::to_string(o.voxel), "threads=" + std::to_string(o.threads)};
    set.insert(set.end(), o.extra.begin(), o.extra.end());
    return set;
  }

  const Calibration calibration;
  const ClassTable classes = ClassTable::ade20k();
  const std::vector<BenchScan> data;
  RunReport report;
  std::unique_ptr<Stage> integrator_stage, stage;
  Integrator* integrator;
};

int benchMesh(const SingleRunOptions* opts) {
  const auto& [beams, scans, threads, voxel, extra, json_path] = *opts;
  IntegratorThenStage run(*opts, StageKind::Mesher, "marching_cubes");
  const Calibration& calibration = run.calibration;
  const ClassTable& classes = run.classes;
  const std::vector<BenchScan>& data = run.data;
  RunReport& report = run.report;
  Integrator* integrator = run.integrator;
  auto* mesher = dynamic_cast<Mesher*>(run.stage.get());
  SemanticMap map(voxel);
  std::vector<double> integrate_s, update_s, ratio;
  std::size_t changed_total = 0;
  for (const BenchScan& s : data) {
    BlockIndexSet changed;
    auto t0 = std::chrono::steady_clock::now();
    integrator->integrate(s.points, s.T_W_L, map, changed);
    integrate_s.push_back(secondsSince(t0));
    t0 = std::chrono::steady_clock::now();
    mesher->update(map, changed);
    update_s.push_back(secondsSince(t0));
    ratio.push_back(update_s.back() / integrate_s.back());
    changed_total += changed.size();
  }
  auto t0 = std::chrono::steady_clock::now();
  const std::size_t faces_incremental = mesher->mesh().faces.size();
  const double weld_s = secondsSince(t0);
  // A full extraction of the final map with a fresh mesher.
  std::vector<std::string> full_set = IntegratorThenStage::stageOverrides(*opts);
  full_set.push_back("update_every=1");  // mesh at once, whatever the incremental settings
  auto full_stage = makeBenchStage(StageKind::Mesher, "marching_cubes", full_set, calibration, classes);
  auto* full = dynamic_cast<Mesher*>(full_stage.get());
  full->start(report);
  BlockIndexSet all;
  for (const BlockIndex& b : map.blockIndices()) all.insert(b);
  t0 = std::chrono::steady_clock::now();
  full->update(map, all);
  const std::size_t faces = full->mesh().faces.size();
  const double full_s = secondsSince(t0);
  const TimingStats ti = timingStats(integrate_s), tu = timingStats(update_s), tr = timingStats(ratio);
  std::printf("map: %zu blocks (%zu voxels), %d scans of %d beams at %.3f m, %.0f changed blocks per scan\n", map.blockCount(),
              map.voxelCount(), scans, beams, voxel, static_cast<double>(changed_total) / scans);
  std::printf("integration per scan:        median %.2f ms, p95 %.2f ms\n", ti.median_ms, ti.p95_ms);
  double sum_i = 0, sum_u = 0;
  for (double x : integrate_s) sum_i += x;
  for (double x : update_s) sum_u += x;
  std::printf("incremental mesh per scan:   median %.2f ms, p95 %.2f ms, mean %.2f ms; %.0f %% of the integration time "
              "(sum over scans; median per scan %.0f %%)\n",
              tu.median_ms, tu.p95_ms, tu.mean_ms, 100 * sum_u / sum_i, 100 * tr.median_ms / 1e3);
  std::printf("welding the mesh at the end: %.1f ms (%zu triangles)\n", 1e3 * weld_s, faces_incremental);
  std::printf("full extraction:             %.1f ms for %zu triangles (%.2f M triangles/s)\n", 1e3 * full_s, faces, faces / full_s / 1e6);
  std::printf("blocks meshed per scan: %.0f, changed but within the remesh tolerance: %.0f\n",
              static_cast<double>(report.counter("mesher.blocks_meshed") - static_cast<std::int64_t>(map.blockCount())) / scans,
              static_cast<double>(report.counter("mesher.blocks_within_tolerance")) / scans);
  std::printf("peak RSS: %.1f MiB\n", static_cast<double>(peakRssBytes()) / (1024.0 * 1024.0));
  if (!json_path.empty()) {
    const nlohmann::json j = {{"beams", beams}, {"voxel_size", voxel}, {"scans", scans}, {"blocks", map.blockCount()},
                              {"voxels", map.voxelCount()}, {"integrate_median_ms", ti.median_ms}, {"update_median_ms", tu.median_ms},
                              {"update_p95_ms", tu.p95_ms}, {"update_over_integration_median", tr.median_ms / 1e3},
                              {"update_mean_ms", tu.mean_ms}, {"update_over_integration_total", sum_u / sum_i},
                              {"weld_ms", 1e3 * weld_s}, {"full_ms", 1e3 * full_s}, {"triangles", faces}};
    writeFileAtomically(json_path, j.dump(2) + "\n");
  }
  return kOk;
}

int benchUncertainty(const SingleRunOptions* opts) {
  const auto& [beams, scans, threads, voxel, extra, json_path] = *opts;
  IntegratorThenStage run(*opts, StageKind::Uncertainty, "uncertainty");
  const std::vector<BenchScan>& data = run.data;
  RunReport& report = run.report;
  Integrator* integrator = run.integrator;
  auto* uncertainty = dynamic_cast<Uncertainty*>(run.stage.get());
  // As the pipeline does: the integrator's grouped points, when both sides support it
  // (the integration times below then include keeping them).
  const UncertaintyFeed feed(integrator, uncertainty);
  // The same scans integrated without the stage too, into a map of their own: what the
  // stage adds to a scan is measured against this, because besides its own time it costs
  // the integrator cache (its passes evict the map blocks the next scan would reuse).
  // Scan by scan, interleaved with the measured pass, so that both see the machine in the
  // same state: on a shared machine, passes run one after the other drift by more than
  // the stage costs. A warm-up pass first: the first pass of a process also
  // pays for growing the heap (page faults) that the later ones reuse.
  auto makeAlone = [&] {
    auto stage = makeBenchStage(StageKind::Integrator, "semantic_tsdf", IntegratorThenStage::integratorOverrides(*opts), run.calibration,
                                run.classes);
    return stage;
  };
  RunReport alone_report;
  {
    const auto warm_stage = makeAlone();
    auto* warm = dynamic_cast<Integrator*>(warm_stage.get());
    warm->start(alone_report);
    SemanticMap warm_map(voxel);
    for (const BenchScan& s : data) {
      BlockIndexSet changed;
      warm->integrate(s.points, s.T_W_L, warm_map, changed);
    }
  }
  const auto alone_stage = makeAlone();
  auto* alone = dynamic_cast<Integrator*>(alone_stage.get());
  alone->start(alone_report);
  SemanticMap alone_map(voxel);
  double sum_alone = 0;
  SemanticMap map(voxel);
  std::vector<double> integrate_s, uncertainty_s;
  // Which of the two goes first alternates, so that neither always finds the scan's
  // points in cache.
  for (std::size_t k = 0; k < data.size(); ++k) {
    const BenchScan& s = data[k];
    auto integrateAlone = [&] {
      BlockIndexSet changed;
      const auto t0 = std::chrono::steady_clock::now();
      alone->integrate(s.points, s.T_W_L, alone_map, changed);
      sum_alone += secondsSince(t0);
    };
    if (k % 2 == 0) integrateAlone();
    BlockIndexSet changed;
    auto t0 = std::chrono::steady_clock::now();
    integrator->integrate(s.points, s.T_W_L, map, changed);
    integrate_s.push_back(secondsSince(t0));
    t0 = std::chrono::steady_clock::now();
    feed(s.points, s.T_W_L);
    uncertainty->update(map, changed);
    uncertainty_s.push_back(secondsSince(t0));
    if (k % 2 == 1) integrateAlone();
  }
  auto t0 = std::chrono::steady_clock::now();
  uncertainty->finish();  // scores the last scans' hits and counts the categories
  const double finish_s = secondsSince(t0);
  double sum_i = 0, sum_u = 0;
  for (double x : integrate_s) sum_i += x;
  for (double x : uncertainty_s) sum_u += x;
  const TimingStats ti = timingStats(integrate_s), tu = timingStats(uncertainty_s);
  std::printf("%d scans of %d beams at %.3f m; map %zu blocks\n", scans, beams, voxel, map.blockCount());
  std::printf("integration per scan: median %.2f ms, p95 %.2f ms, mean %.2f ms\n", ti.median_ms, ti.p95_ms, ti.mean_ms);
  std::printf("uncertainty per scan: median %.2f ms, p95 %.2f ms, max %.2f ms, mean %.2f ms; %.1f %% of the integration time (sums over scans)\n",
              tu.median_ms, tu.p95_ms, tu.max_ms, tu.mean_ms, 100 * sum_u / sum_i);
  std::printf("added per scan, against the integration alone (%.2f ms mean): %.2f ms = %.1f %% (integration and stage %.2f ms)\n",
              1e3 * sum_alone / scans, 1e3 * (sum_i + sum_u - sum_alone) / scans, 100 * (sum_i + sum_u - sum_alone) / sum_alone,
              1e3 * (sum_i + sum_u) / scans);
  std::printf("of which folding points into statistics %.2f ms per scan (grouped by %s), scoring voxels %.2f ms per scan (every update_every scans)\n",
              1e3 * report.stageTime("uncertainty.fold_points") / scans, feed.grouped() ? "the integrator" : "the stage",
              1e3 * report.stageTime("uncertainty.score_voxels") / scans);
  std::printf("voxel scorings: %.0f per scan; end of run (last scores + breakdown): %.1f ms\n",
              static_cast<double>(report.counter("uncertainty.voxel_updates")) / scans, 1e3 * finish_s);
  std::printf("point statistics: %.1f MiB; peak RSS (both maps, the integration-only one too): %.1f MiB\n", static_cast<double>(report.counter("uncertainty.statistics_bytes")) / (1024.0 * 1024.0),
              static_cast<double>(peakRssBytes()) / (1024.0 * 1024.0));
  if (!json_path.empty()) {
    const nlohmann::json j = {{"beams", beams}, {"voxel_size", voxel}, {"scans", scans}, {"integrate_median_ms", ti.median_ms},
                              {"integrate_mean_ms", ti.mean_ms}, {"uncertainty_median_ms", tu.median_ms}, {"uncertainty_p95_ms", tu.p95_ms}, {"uncertainty_max_ms", tu.max_ms},
                              {"uncertainty_mean_ms", tu.mean_ms}, {"uncertainty_over_integration", sum_u / sum_i},
                              {"integrate_alone_mean_ms", 1e3 * sum_alone / scans},
                              {"added_over_integration_alone", (sum_i + sum_u - sum_alone) / sum_alone},
                              {"finish_ms", 1e3 * finish_s}, {"grouped_by_integrator", feed.grouped()}};
    writeFileAtomically(json_path, j.dump(2) + "\n");
  }
  return kOk;
}

}  // namespace

void addBenchCommands(CLI::App& app, Action& action) {
  CLI::App* bench = app.add_subcommand("bench", "throughput and memory of the hot stages on simulator scans");
  bench->require_subcommand(1, 1);

  auto i = std::make_shared<IntegrateArgs>();
  CLI::App* integrate = bench->add_subcommand(
      "integrate",
      "integrates simulator scans of the hall walk and prints ms per scan (median, p95), points/s, voxel updates per\n"
      "point, bytes per voxel and memory, per configuration");
  integrate->add_option("--beams", i->beams, "LiDAR beams")->check(listOf({"16", "32", "64"}))->capture_default_str();
  integrate->add_option("--columns", i->columns, "columns per revolution")->check(wholeIn(16, 8192))->capture_default_str();
  integrate->add_option("--voxel", i->voxels, "voxel sizes in metres")->check(finiteListIn(0.01, 10))->capture_default_str();
  integrate->add_option("--strategies", i->strategies, "integration strategies")
      ->check(listOf({"simple", "merged", "fast", "reference"}))->capture_default_str();
  integrate->add_option("--semantics", i->semantics, "label-aware fusion on, off or both")->check(listOf({"on", "off"}))->capture_default_str();
  integrate->add_option("--fine-level", i->fine_level, "class-adaptive resolution (with semantics) on, off or both")
      ->check(listOf({"on", "off"}))
      ->capture_default_str();
  integrate->add_option("--scans", i->scans, "scans per configuration")->check(wholeIn(1, 100000))->capture_default_str();
  integrate->add_option("--threads", i->threads, "integrator threads, 0 = all cores")->check(wholeIn(0, 1024))->capture_default_str();
  addSetOption(*integrate, i->extra, "any other semantic_tsdf parameter (repeatable)");
  integrate->add_flag("--phases", i->phases, "also print the mean time of each phase of the integration");
  integrate->add_option("--json", i->json_path, "also write the results as JSON")->type_name("FILE");
  integrate->callback([&action, i] { action = [i] { return benchIntegrate(*i); }; });

  auto m = std::make_shared<SingleRunOptions>(SingleRunOptions{64, 60, 0, 0.1, {}, ""});
  CLI::App* mesh = bench->add_subcommand(
      "mesh",
      "integrates simulator scans and meshes after each one: incremental update ms per scan (median, p95) against\n"
      "that scan's integration, then a full extraction of the final map");
  addSingleRunOptions(*mesh, *m, "marching_cubes");
  mesh->callback([&action, m] { action = [m] { return benchMesh(m.get()); }; });

  auto u = std::make_shared<SingleRunOptions>(SingleRunOptions{32, 100, 0, 0.1, {}, ""});
  CLI::App* uncertainty = bench->add_subcommand(
      "uncertainty",
      "integrates simulator scans and runs the uncertainty stage after each one: its ms per scan (median, p95, worst,\n"
      "mean), its total time as a share of the integration's, and what it adds to a scan against the same scans\n"
      "integrated without it (interleaved scan by scan)");
  addSingleRunOptions(*uncertainty, *u, "uncertainty");
  uncertainty->callback([&action, u] { action = [u] { return benchUncertainty(u.get()); }; });

  addBenchPipelineCommands(*bench, action);
}

}  // namespace semesh::cli
