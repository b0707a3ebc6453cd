// The semesh command: one CLI11 application with a subcommand per command.
#include <malloc.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "commands.hpp"
#include "semesh/errors.hpp"

namespace {

const char* kUsageText =
    "usage: semesh <command> [options]      (semesh <command> --help for its options)\n"
    "\n"
    "commands:\n"
    "  run PIPELINE.yaml [--set stage.key=value]... [--out DIR] [--quiet] [--view]\n"
    "      [--load-map MAP.smap] [--save-map MAP.smap [--save-map-every N]]\n"
    "                        run a pipeline on its recording; writes DIR/report.json\n"
    "  validate PIPELINE.yaml [--set stage.key=value]... [--skip-inputs]\n"
    "                        check a pipeline as 'run' would, without running it\n"
    "  info RECORDING.bag [--pipeline PIPELINE.yaml] [--json OUT]\n"
    "                        topics, counts, rates, time span, point fields and images of a recording\n"
    "  plugins [NAME]        list plugins by stage, or one plugin's parameters\n"
    "  sim [--duration S] [--seed N] [--out DIR] [...]\n"
    "                        write a simulated recording with exact ground truth\n"
    "  eval traj --est A.tum --gt B.tum [--align se3|sim3|none] [--json OUT]\n"
    "                        ATE and RPE of a trajectory against ground truth\n"
    "  eval labels --labelled OUT/labelled --gt REC/gt_labels [--json OUT]\n"
    "                        label-transfer precision and coverage per class\n"
    "  eval mesh --mesh M.ply --gt G.ply|G.pcd [...]\n"
    "                        mesh accuracy, completeness and F1 (per threshold, per class)\n"
    "  eval panoptic --mesh M.ply --gt G.ply [--align T.json] [--json OUT] [--md OUT]\n"
    "                        panoptic quality (PQ, SQ, RQ) per class, things and stuff; whole objects\n"
    "  eval uncertainty --mesh M.ply --gt-mesh G.ply [...]\n"
    "                        where uncertainty flags land against creases and class boundaries\n"
    "  ablate GRID.yaml [--out DIR] [--jobs N] [--executor local|slurm]\n"
    "                        every variant of a pipeline on every recording, evaluated; table, CSV, plots\n"
    "  batch LIST [--pipeline PIPELINE.yaml] [--out DIR] [--jobs N] [--executor local|slurm]\n"
    "                        one pipeline on every recording of a list, each in DIR/<name>; a table of the runs\n"
    "  remesh MAP.smap [--set mesher.key=value]... [--out DIR]\n"
    "                        mesh and export a map saved by run --save-map again, without the recording\n"
    "  view FILE... [--color MODE] [--screenshot PNG] [--camera top|iso|fit]\n"
    "                        show meshes and clouds coloured by class, instance, uncertainty, error...\n"
    "  bench integrate|mesh|uncertainty|pipeline|export [...]\n"
    "                        throughput and memory of the integrator / the mesher / the uncertainty stage;\n"
    "                        the whole pipeline (real-time factor, CPU per stage and thread); MB/s per exporter\n"
    "\n"
    "exit codes: 0 ok, 1 run failed (bad data, I/O), 2 bad command line or config, 130 interrupted\n";

/// A run allocates and frees the same large buffers scan after scan (clouds, masks, the
/// integrator's per-scan lists). glibc's defaults give blocks above 128 kB back to the
/// kernel on free and trim the heap top past 128 kB, so each scan faults the same pages in
/// again; on a virtual machine those page faults were a tenth of a run's CPU time. Freed
/// memory is kept for reuse instead (peak memory is the same: it is what the run holds at
/// once). A user's own MALLOC_* or GLIBC_TUNABLES settings are left alone.
void keepFreedMemoryForReuse() {
  for (const char* own : {"MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_", "MALLOC_TOP_PAD_", "GLIBC_TUNABLES"})
    if (std::getenv(own)) return;
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's largest: blocks below it come from the heap
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace semesh::cli;
  keepFreedMemoryForReuse();
  if (argc < 2) {
    std::fputs(kUsageText, stderr);
    return kUsage;
  }
  const std::string cmd = argv[1];
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    std::fputs(kUsageText, stdout);
    return kOk;
  }
  if (cmd == "--version") {
    std::puts("semesh " SEMESH_VERSION_STRING);
    return kOk;
  }
  CLI::App app("semesh: LiDAR + IMU + RGB recordings to semantically labelled meshes", "semesh");
  Action action;
  addRunCommands(app, action);
  addPluginsCommand(app, action);
  addSimCommand(app, action);
  addEvalCommands(app, action);
  addBenchCommands(app, action);
  addAblateCommand(app, action);
  addBatchCommand(app, action);
  addViewCommand(app, action);
  addRemeshCommand(app, action);
  addInfoCommand(app, action);
  app.require_subcommand(1, 1);
  bool known = false;
  for (const CLI::App* sub : app.get_subcommands({})) known = known || sub->get_name() == cmd;
  if (!known) {
    std::fprintf(stderr, "semesh: unknown command '%s'\n\n%s", cmd.c_str(), kUsageText);
    return kUsage;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // Every other parse problem (unknown option, a value out of its range, a missing
    // argument) is a usage error: exit 2 with the option named.
    std::string where = "semesh";
    for (const CLI::App* sub = &app; sub != nullptr;) {
      const auto chosen = sub->get_subcommands();
      sub = chosen.empty() ? nullptr : chosen.front();
      if (sub) where += " " + sub->get_name();
    }
    std::fprintf(stderr, "%s: %s\nRun '%s --help' for the options.\n", where.c_str(), e.what(), where.c_str());
    return kUsage;
  }
  if (!action) {
    std::fputs(kUsageText, stderr);
    return kUsage;
  }
  try {
    return action();
  } catch (const semesh::ConfigError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return kUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semesh: %s\n", e.what());
    return kFailed;
  }
}
