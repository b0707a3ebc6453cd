#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <memory>
#include <unistd.h>

#include "commands.hpp"
#include "semesh/log.hpp"
#include "semesh/host/pipeline.hpp"

namespace semesh::cli {

namespace {

struct RunArgs {
  std::string pipeline;
  std::vector<std::string> overrides;
  std::string out_dir = "semesh_out";
  bool quiet = false;
  bool progress = true;
  bool view = false;
  std::string load_map, save_map;
  std::size_t save_map_every = 0;
};

/// --view: the pipeline's observers plus a live viewer (unless it already has one).
void addViewer(PipelineConfig& cfg) {
  std::size_t observers = 0;
  for (const StageConfig& s : cfg.stages)
    if (s.kind == StageKind::Observer) {
      if (s.plugin == "vtk_viewer" && s.enabled) return;
      ++observers;
    }
  StageConfig viewer;
  viewer.kind = StageKind::Observer;
  viewer.path = "observers[" + std::to_string(observers) + "]";
  viewer.plugin = "vtk_viewer";
  viewer.where.file = "command line";
  viewer.where.note = "--view";
  viewer.plugin_where = viewer.where;
  cfg.stages.push_back(viewer);
}

std::atomic<bool> g_interrupt{false};
std::atomic<int> g_signal{0};  ///< the first stopping signal received

/// Ctrl-C, and what a scheduler, `timeout` or a closed terminal sends: all of them finish
/// the current scan and export. A second one ends the process at once.
constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP};

extern "C" void onStopSignal(int sig) {
  if (g_interrupt.exchange(true)) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  g_signal.store(sig);
  const char msg[] = "\nsemesh: stop signal received: finishing the current scan, then exporting (again to abort)\n";
  [[maybe_unused]] auto n = write(STDERR_FILENO, msg, sizeof(msg) - 1);
}

void catchStopSignals(bool on) {
  for (int sig : kStopSignals) std::signal(sig, on ? onStopSignal : SIG_DFL);
}

int validatePipeline(const RunArgs& ra) {
  const PipelineConfig cfg = loadPipelineConfig(ra.pipeline, ra.overrides);
  PluginRegistry registry;
  Pipeline p = buildPipeline(cfg, registry, "");
  std::cout << ra.pipeline << ": ok (" << p.description.size() << " stages";
  for (auto it = p.description.begin(); it != p.description.end(); ++it)
    std::cout << (it == p.description.begin() ? ": " : ", ") << it.key() << "=" << it.value()["plugin"].get<std::string>();
  std::cout << ")\n";
  return kOk;
}

int runPipelineCommand(const RunArgs& ra) {
  if (ra.save_map_every && ra.save_map.empty()) {
    std::fprintf(stderr, "semesh run: --save-map-every needs --save-map FILE\n");
    return kUsage;
  }
  if (ra.quiet) setLogLevel(LogLevel::Warn);
  PipelineConfig cfg = loadPipelineConfig(ra.pipeline, ra.overrides);
  if (ra.view) addViewer(cfg);
  PluginRegistry registry;
  Pipeline p = buildPipeline(cfg, registry, ra.out_dir);

  g_interrupt = false;
  g_signal = 0;
  catchStopSignals(true);
  RunOptions opt;
  opt.out_dir = ra.out_dir;
  opt.progress_on_terminal = ra.progress && !ra.quiet;
  opt.interrupt = &g_interrupt;
  opt.load_map = ra.load_map;
  opt.save_map = ra.save_map;
  opt.save_map_every = ra.save_map_every;
  RunResult result;
  logInfo("running '" + cfg.name + "' -> " + ra.out_dir);
  try {
    runPipeline(p, opt, result);
  } catch (...) {
    catchStopSignals(false);
    if (!ra.quiet) std::cerr << formatSummary(result);
    throw;
  }
  catchStopSignals(false);
  if (!ra.quiet) std::cout << formatSummary(result);
  std::cout << "wrote " << ra.out_dir << "/report.json\n";
  // 128 + the signal, as a shell reports a process the signal ended (130 for Ctrl-C).
  return result.interrupted ? 128 + (g_signal.load() ? g_signal.load() : SIGINT) : kOk;
}

}  // namespace

void addRunCommands(CLI::App& app, Action& action) {
  auto ra = std::make_shared<RunArgs>();
  CLI::App* run = app.add_subcommand("run", "run a pipeline on its recording; writes DIR/report.json");
  run->add_option("pipeline", ra->pipeline, "the pipeline file (YAML)")->required()->type_name("PIPELINE.yaml");
  addSetOption(*run, ra->overrides, "override a stage's parameter (repeatable), e.g. --set integrator.voxel_size=0.05");
  run->add_option("--out", ra->out_dir, "output folder")->capture_default_str();
  run->add_flag("--quiet", ra->quiet, "warnings and errors only, no summary");
  run->add_flag("!--no-progress", ra->progress, "no progress bar");
  run->add_flag("--view", ra->view, "watch the run in a VTK window (the vtk_viewer observer; see `semesh plugins vtk_viewer`)");
  run->add_option("--load-map", ra->load_map, "continue integrating into a saved map")->type_name("MAP.smap");
  run->add_option("--save-map", ra->save_map,
                                      "save the map at the end, whatever ends the run (also Ctrl-C); `semesh remesh` meshes it again")
                          ->type_name("MAP.smap");
  run->add_option("--save-map-every", ra->save_map_every, "also save the map every N scans")
      ->check(wholeIn(1, 1e9))->type_name("N");
  run->callback([&action, ra] { action = [ra] { return runPipelineCommand(*ra); }; });

  auto va = std::make_shared<RunArgs>();
  CLI::App* validate = app.add_subcommand("validate", "check a pipeline as 'run' would, without running it");
  validate->add_option("pipeline", va->pipeline, "the pipeline file (YAML)")->required()->type_name("PIPELINE.yaml");
  addSetOption(*validate, va->overrides, "override a stage's parameter (repeatable)");
  validate->callback([&action, va] { action = [va] { return validatePipeline(*va); }; });
}

}  // namespace semesh::cli
