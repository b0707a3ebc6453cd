#pragma once
// The semesh command line, parsed with CLI11: each command file adds its subcommand(s) to
// the application and, in the subcommand's callback, sets the action the parsed line runs.
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace semesh::cli {

/// Exit codes of the semesh command.
enum ExitCode : int {
  kOk = 0,
  kFailed = 1,       ///< the run hit bad data or an I/O problem
  kUsage = 2,        ///< bad command line, pipeline or calibration file
  kInterrupted = 130 ///< stopped by Ctrl-C (what was built has been written)
};

/// What the parsed command line runs; the chosen subcommand's callback sets it.
using Action = std::function<int()>;

/// Adds one or more subcommands to the application.
using AddCommands = void (*)(CLI::App& app, Action& action);

/// Parses `argv` against the given commands and runs the chosen one; the exit code (usage
/// errors name the option, errors from the command are caught and printed).
int runCommandLine(int argc, char** argv, const std::vector<AddCommands>& commands);

/// The usage text `semesh --help` prints.
const char* usageText();

/// The tools module's entry point (tools_main.cpp): runCommandLine with the tool commands.
#define SEMESH_TOOLS_ENTRY "semesh_tools_main"

/// The check of a numeric option: a finite number in [lo, hi]. CLI11's own Range lets NaN
/// through (every comparison with NaN is false); this one names the option's range.
CLI::Validator finiteIn(double lo, double hi);

/// The check of an integer option: a whole number in [lo, hi].
CLI::Validator wholeIn(double lo, double hi);

/// Like finiteIn, for a comma-separated list of numbers ("0.05,0.1").
CLI::Validator finiteListIn(double lo, double hi);

/// Splits "a,b,c" (empty items dropped).
std::vector<std::string> splitList(const std::string& s);

/// The bytes of `path` ("" when it cannot be read: callers check the file first).
std::string readWholeFile(const std::string& path);

/// `s` in single quotes for a POSIX shell (a quote inside becomes '\'').
std::string shellQuote(const std::string& s);

/// `--set stage.key=value`, repeatable, into `into`.
CLI::Option* addSetOption(CLI::App& cmd, std::vector<std::string>& into, const std::string& help);

void addRunCommands(CLI::App& app, Action& action);  // run, validate
void addPluginsCommand(CLI::App& app, Action& action);
void addSimCommand(CLI::App& app, Action& action);
void addEvalCommands(CLI::App& app, Action& action);  // eval traj|labels|mesh|uncertainty
void addEvalMeshCommand(CLI::App& eval, Action& action);
void addEvalUncertaintyCommand(CLI::App& eval, Action& action);
void addEvalPanopticCommand(CLI::App& eval, Action& action);
void addBenchCommands(CLI::App& app, Action& action);  // bench integrate|mesh|uncertainty|pipeline|export
void addBenchPipelineCommands(CLI::App& bench, Action& action);  // bench pipeline|export
void addAblateCommand(CLI::App& app, Action& action);
void addBatchCommand(CLI::App& app, Action& action);
void addViewCommand(CLI::App& app, Action& action);
void addRemeshCommand(CLI::App& app, Action& action);
void addInfoCommand(CLI::App& app, Action& action);

}  // namespace semesh::cli
