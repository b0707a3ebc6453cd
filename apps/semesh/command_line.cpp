#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "commands.hpp"
#include "semesh/errors.hpp"

namespace semesh::cli {

namespace {

const char* const kUsageText =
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

std::string rangeText(double lo, double hi) {
  std::ostringstream s;
  s << "[" << lo << ", " << hi << "]";
  return s.str();
}

/// Empty when `text` is a finite number in [lo, hi], else what is wrong with it.
std::string checkNumber(const std::string& text, double lo, double hi, bool whole = false) {
  char* end = nullptr;
  const double x = std::strtod(text.c_str(), &end);
  const char* what = whole ? "a whole number" : "a number";
  if (text.empty() || end == nullptr || *end != '\0' || (whole && std::isfinite(x) && x != std::floor(x)))
    return "'" + text + "' is not " + what + " (expected one in " + rangeText(lo, hi) + ")";
  if (!std::isfinite(x) || x < lo || x > hi) return "'" + text + "' is outside " + rangeText(lo, hi);
  return {};
}

}  // namespace

CLI::Validator finiteIn(double lo, double hi) {
  return CLI::Validator([lo, hi](std::string& text) { return checkNumber(text, lo, hi); }, "NUMBER in " + rangeText(lo, hi));
}

CLI::Validator wholeIn(double lo, double hi) {
  return CLI::Validator([lo, hi](std::string& text) { return checkNumber(text, lo, hi, true); }, "INTEGER in " + rangeText(lo, hi));
}

CLI::Validator finiteListIn(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) {
        for (const std::string& item : splitList(text)) {
          const std::string problem = checkNumber(item, lo, hi);
          if (!problem.empty()) return problem;
        }
        return std::string();
      },
      "LIST of numbers in " + rangeText(lo, hi));
}

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

std::string readWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string shellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

CLI::Option* addSetOption(CLI::App& cmd, std::vector<std::string>& into, const std::string& help) {
  return cmd.add_option("--set", into, help)->allow_extra_args(false)->type_name("KEY=VALUE");
}

const char* usageText() { return kUsageText; }

int runCommandLine(int argc, char** argv, const std::vector<AddCommands>& commands) {
  const std::string cmd = argv[1];
  CLI::App app("semesh: LiDAR + IMU + RGB recordings to semantically labelled meshes", "semesh");
  Action action;
  for (AddCommands add : commands) add(app, action);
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

}  // namespace semesh::cli
