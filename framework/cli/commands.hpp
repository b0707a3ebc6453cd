#pragma once
#include <string>
#include <vector>

namespace semesh::cli {

/// Exit codes of the semesh command.
enum ExitCode : int {
  kOk = 0,
  kFailed = 1,       ///< the run hit bad data or an I/O problem
  kUsage = 2,        ///< bad command line, pipeline or calibration file
  kInterrupted = 130 ///< stopped by Ctrl-C (what was built has been written)
};

using Args = std::vector<std::string>;

int cmdRun(const Args& args);
int cmdValidate(const Args& args);
int cmdPlugins(const Args& args);
int cmdSim(const Args& args);
int cmdEval(const Args& args);
int evalMesh(const Args& args);
int evalUncertainty(const Args& args);
int cmdBench(const Args& args);
int cmdAblate(const Args& args);
int cmdView(const Args& args);
int cmdRemesh(const Args& args);

}  // namespace semesh::cli
