// The semesh command: run, validate, plugins.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "commands.hpp"
#include "semesh/errors.hpp"

namespace {

const char* kUsageText =
    "usage: semesh <command> [options]\n"
    "\n"
    "commands:\n"
    "  run PIPELINE.yaml [--set stage.key=value]... [--out DIR] [--quiet] [--view]\n"
    "      [--load-map MAP.smap] [--save-map MAP.smap [--save-map-every N]]\n"
    "                        run a pipeline on its recording; writes DIR/report.json\n"
    "  validate PIPELINE.yaml [--set stage.key=value]...\n"
    "                        check a pipeline as 'run' would, without running it\n"
    "  plugins [NAME]        list plugins by stage, or one plugin's parameters\n"
    "  sim [--duration S] [--seed N] [--out DIR] [...]\n"
    "                        write a simulated recording with exact ground truth (--help)\n"
    "  eval traj --est A.tum --gt B.tum [--align se3|sim3|none] [--json OUT]\n"
    "                        ATE and RPE of a trajectory against ground truth\n"
    "  eval mesh --mesh M.ply --gt G.ply|G.pcd [...]\n"
    "                        mesh accuracy, completeness and F1 (per threshold, per class)\n"
    "  ablate GRID.yaml [--out DIR] [--jobs N]\n"
    "                        every variant of a pipeline on every recording, evaluated; table, CSV, plots\n"
    "  remesh MAP.smap [--set mesher.key=value]... [--out DIR]\n"
    "                        mesh and export a map saved by run --save-map again, without the recording\n"
    "  view FILE... [--color MODE] [--screenshot PNG] [--camera top|iso|fit]\n"
    "                        show meshes and clouds coloured by class, instance, uncertainty, error...\n"
    "  bench integrate|mesh [...]\n"
    "                        throughput and memory of the integrator / the mesher on simulator scans\n"
    "\n"
    "exit codes: 0 ok, 1 run failed (bad data, I/O), 2 bad command line or config, 130 interrupted\n";

}  // namespace

int main(int argc, char** argv) {
  using namespace semesh::cli;
  if (argc < 2) {
    std::fputs(kUsageText, stderr);
    return kUsage;
  }
  const std::string cmd = argv[1];
  Args args(argv + 2, argv + argc);
  try {
    if (cmd == "run") return cmdRun(args);
    if (cmd == "validate") return cmdValidate(args);
    if (cmd == "plugins") return cmdPlugins(args);
    if (cmd == "sim") return cmdSim(args);
    if (cmd == "eval") return cmdEval(args);
    if (cmd == "bench") return cmdBench(args);
    if (cmd == "ablate") return cmdAblate(args);
    if (cmd == "view") return cmdView(args);
    if (cmd == "remesh") return cmdRemesh(args);
    if (cmd == "--help" || cmd == "-h" || cmd == "help") {
      std::fputs(kUsageText, stdout);
      return kOk;
    }
    if (cmd == "--version") {
      std::puts("semesh " SEMESH_VERSION_STRING);
      return kOk;
    }
    std::fprintf(stderr, "semesh: unknown command '%s'\n\n%s", cmd.c_str(), kUsageText);
    return kUsage;
  } catch (const semesh::ConfigError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return kUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semesh: %s\n", e.what());
    return kFailed;
  }
}
