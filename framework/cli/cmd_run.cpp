#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <unistd.h>

#include "commands.hpp"
#include "semesh/log.hpp"
#include "semesh/pipeline.hpp"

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

bool parseRunArgs(const Args& args, bool allow_out, RunArgs& out, const char* usage) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&](const char* flag) -> const std::string* {
      if (i + 1 >= args.size()) {
        std::fprintf(stderr, "semesh: %s needs a value\n%s", flag, usage);
        return nullptr;
      }
      return &args[++i];
    };
    if (a == "--set") {
      const std::string* v = value("--set");
      if (!v) return false;
      out.overrides.push_back(*v);
    } else if (a.rfind("--set=", 0) == 0) {
      out.overrides.push_back(a.substr(6));
    } else if (allow_out && a == "--out") {
      const std::string* v = value("--out");
      if (!v) return false;
      out.out_dir = *v;
    } else if (allow_out && a == "--quiet") {
      out.quiet = true;
    } else if (allow_out && a == "--no-progress") {
      out.progress = false;
    } else if (allow_out && a == "--view") {
      out.view = true;
    } else if (allow_out && (a == "--load-map" || a == "--save-map" || a == "--save-map-every")) {
      const std::string* v = value(a.c_str());
      if (!v) return false;
      if (a == "--load-map") out.load_map = *v;
      else if (a == "--save-map") out.save_map = *v;
      else {
        char* end = nullptr;
        const unsigned long n = std::strtoul(v->c_str(), &end, 10);
        if (!end || *end || n == 0) {
          std::fprintf(stderr, "semesh: --save-map-every needs a positive number of scans, not '%s'\n%s", v->c_str(), usage);
          return false;
        }
        out.save_map_every = n;
      }
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "semesh: unknown option '%s'\n%s", a.c_str(), usage);
      return false;
    } else if (out.pipeline.empty()) {
      out.pipeline = a;
    } else {
      std::fprintf(stderr, "semesh: unexpected argument '%s'\n%s", a.c_str(), usage);
      return false;
    }
  }
  if (out.pipeline.empty()) {
    std::fprintf(stderr, "semesh: no pipeline file given\n%s", usage);
    return false;
  }
  return true;
}

std::atomic<bool> g_interrupt{false};

extern "C" void onSigint(int) {
  if (g_interrupt.exchange(true)) {
    // Second Ctrl-C: the user really wants out now.
    std::signal(SIGINT, SIG_DFL);
    std::raise(SIGINT);
    return;
  }
  const char msg[] = "\nsemesh: interrupt received: finishing the current scan, then exporting (Ctrl-C again to abort)\n";
  [[maybe_unused]] auto n = write(STDERR_FILENO, msg, sizeof(msg) - 1);
}

const char* kRunUsage =
    "usage: semesh run PIPELINE.yaml [--set stage.key=value]... [--out DIR] [--quiet] [--no-progress] [--view]\n"
    "                 [--load-map MAP.smap] [--save-map MAP.smap [--save-map-every N]]\n"
    "  --view            watch the run in a VTK window (the vtk_viewer observer; see `semesh plugins vtk_viewer`)\n"
    "  --load-map FILE   continue integrating into a saved map\n"
    "  --save-map FILE   save the map at the end, whatever ends the run (also Ctrl-C); `semesh remesh` meshes it again\n"
    "  --save-map-every N  also every N scans\n";
const char* kValidateUsage = "usage: semesh validate PIPELINE.yaml [--set stage.key=value]...\n";

}  // namespace

int cmdValidate(const Args& args) {
  RunArgs ra;
  if (!parseRunArgs(args, false, ra, kValidateUsage)) return kUsage;
  const PipelineConfig cfg = loadPipelineConfig(ra.pipeline, ra.overrides);
  PluginRegistry registry;
  Pipeline p = buildPipeline(cfg, registry, "");
  std::cout << ra.pipeline << ": ok (" << p.description.size() << " stages";
  for (auto it = p.description.begin(); it != p.description.end(); ++it)
    std::cout << (it == p.description.begin() ? ": " : ", ") << it.key() << "=" << it.value()["plugin"].get<std::string>();
  std::cout << ")\n";
  return kOk;
}

int cmdRun(const Args& args) {
  RunArgs ra;
  if (!parseRunArgs(args, true, ra, kRunUsage)) return kUsage;
  if (ra.quiet) setLogLevel(LogLevel::Warn);
  PipelineConfig cfg = loadPipelineConfig(ra.pipeline, ra.overrides);
  if (ra.view) addViewer(cfg);
  PluginRegistry registry;
  Pipeline p = buildPipeline(cfg, registry, ra.out_dir);

  g_interrupt = false;
  std::signal(SIGINT, onSigint);
  RunOptions opt;
  opt.out_dir = ra.out_dir;
  opt.progress_on_terminal = ra.progress && !ra.quiet;
  opt.interrupt = &g_interrupt;
  opt.load_map = ra.load_map;
  opt.save_map = ra.save_map;
  opt.save_map_every = ra.save_map_every;
  if (ra.save_map_every && ra.save_map.empty()) {
    std::fprintf(stderr, "semesh: --save-map-every needs --save-map FILE\n%s", kRunUsage);
    return kUsage;
  }
  RunResult result;
  logInfo("running '" + cfg.name + "' -> " + ra.out_dir);
  try {
    runPipeline(p, opt, result);
  } catch (...) {
    std::signal(SIGINT, SIG_DFL);
    if (!ra.quiet) std::cerr << formatSummary(result);
    throw;
  }
  std::signal(SIGINT, SIG_DFL);
  if (!ra.quiet) std::cout << formatSummary(result);
  std::cout << "wrote " << ra.out_dir << "/report.json\n";
  return result.interrupted ? kInterrupted : kOk;
}

}  // namespace semesh::cli
