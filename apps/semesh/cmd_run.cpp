#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <fstream>
#include <memory>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <boost/filesystem.hpp>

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
  bool verbose = false;
  bool progress = true;
  bool view = false;
  bool skip_inputs = false;  ///< validate: stages and parameters only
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

/// One run per output folder: an advisory lock on OUT/.semesh.lock, which names the process
/// holding it. Two runs into one folder would mix their files; the second one is refused.
/// The kernel releases the lock when the process ends, however it ends.
class OutputFolderLock {
 public:
  explicit OutputFolderLock(const std::string& out_dir) : path_((boost::filesystem::path(out_dir) / ".semesh.lock").string()) {
    boost::filesystem::create_directories(out_dir);
    fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd_ < 0) {
      error_ = "cannot open " + path_ + ": " + std::strerror(errno);
      return;
    }
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      char holder[64] = {};
      [[maybe_unused]] const auto n = ::pread(fd_, holder, sizeof holder - 1, 0);
      error_ = "another semesh run (" + std::string(holder[0] ? holder : "pid unknown") + ") is writing to " + out_dir +
               "; give this one another --out";
      return;
    }
    const std::string me = "pid " + std::to_string(::getpid());
    const bool named = ::ftruncate(fd_, 0) == 0 && ::pwrite(fd_, me.data(), me.size(), 0) == static_cast<ssize_t>(me.size());
    (void)named;  // the name is only for a second run's message; the lock holds without it
  }
  ~OutputFolderLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  OutputFolderLock(const OutputFolderLock&) = delete;
  OutputFolderLock& operator=(const OutputFolderLock&) = delete;
  /// Empty when the folder is this process's.
  const std::string& error() const { return error_; }

 private:
  std::string path_, error_;
  int fd_ = -1;
};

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
  const nlohmann::json stages = ra.skip_inputs ? checkPipelineConfig(cfg, registry) : buildPipeline(cfg, registry, "").description;
  std::cout << ra.pipeline << ": ok (" << stages.size() << " stages";
  for (auto it = stages.begin(); it != stages.end(); ++it)
    std::cout << (it == stages.begin() ? ": " : ", ") << it.key() << "=" << it.value()["plugin"].get<std::string>();
  std::cout << ")" << (ra.skip_inputs ? "; the recording, calibration and other input files were not opened" : "") << "\n";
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
  // Before the stages are built: some create their folders under --out.
  const OutputFolderLock lock(ra.out_dir);
  if (!lock.error().empty()) {
    std::fprintf(stderr, "semesh run: %s\n", lock.error().c_str());
    return kUsage;
  }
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
    if (!ra.quiet) std::cerr << formatSummary(result, ra.out_dir, ra.verbose);
    throw;
  }
  catchStopSignals(false);
  if (!ra.quiet) std::cout << formatSummary(result, ra.out_dir, ra.verbose);
  else std::cout << "wrote " << ra.out_dir << "/report.json\n";
  // 128 + the signal, as a shell reports a process the signal ended (130 for Ctrl-C).
  return result.interrupted ? 128 + (g_signal.load() ? g_signal.load() : SIGINT) : kOk;
}

}  // namespace

void addRunCommands(CLI::App& app, Action& action) {
  auto ra = std::make_shared<RunArgs>();
  CLI::App* run = app.add_subcommand("run", "run a pipeline on its recording; writes DIR/report.json");
  run->add_option("pipeline", ra->pipeline, "the pipeline file (YAML)")->required()->type_name("PIPELINE.yaml");
  addSetOption(*run, ra->overrides, "override a stage's parameter (repeatable), e.g. --set map.voxel_size=0.05; LIST+=PLUGIN or LIST+={plugin: NAME, key: value} adds an entry to filters, exporters or observers");
  run->add_option("--out", ra->out_dir, "output folder")->capture_default_str();
  run->add_flag("--quiet", ra->quiet, "warnings and errors only, no summary");
  run->add_flag("--verbose", ra->verbose, "the summary also gives the time per stage and per scan and every counter (all are in report.json)");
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
  addSetOption(*validate, va->overrides, "override a stage's parameter (repeatable); LIST+=PLUGIN adds a list entry");
  validate->add_flag("--skip-inputs", va->skip_inputs,
                      "check the stages, plugins, parameters and class table only, without opening the recording, the "
                      "calibration or any other input (a pipeline written for data not on this machine)");
  validate->callback([&action, va] { action = [va] { return validatePipeline(*va); }; });
}

}  // namespace semesh::cli
