#pragma once
// What `semesh ablate` and `semesh batch` share about their runs: each is a `semesh run`
// in a process of its own (a run that crashes or is killed takes no other run with it),
// and a finished run is known again by a fingerprint of what it depended on.
#include <string>
#include <vector>

namespace semesh::cli {

struct ChildRun {
  int exit_code = 0;         ///< the run's exit code; 128 + the signal when a signal ended it
  bool interrupted = false;  ///< ended by Ctrl-C (SIGINT or exit 130): it wrote what it had built
  double wall_s = 0;
};

/// `semesh run PIPELINE --quiet --out OUT_DIR --set S...` from the folder `cwd` (where the
/// list's or grid's relative paths resolve), its output in OUT_DIR/run.log.
ChildRun runPipelineChild(const std::string& cwd, const std::string& pipeline, const std::string& out_dir,
                          const std::vector<std::string>& sets);

/// While it lives, Ctrl-C (SIGINT) is passed on to every run under way: each writes what it
/// has built and ends with 130 (a second Ctrl-C aborts them, as it aborts `semesh run`).
/// The runs sit in process groups of their own, so a terminal's Ctrl-C reaches only this
/// process, and the runs hear it once, from here; `requested()` tells the caller to start
/// no further runs.
class InterruptForwarding {
 public:
  InterruptForwarding();
  ~InterruptForwarding();
  InterruptForwarding(const InterruptForwarding&) = delete;
  InterruptForwarding& operator=(const InterruptForwarding&) = delete;
  static bool requested();

 private:
  void (*previous_)(int);
};

/// The text a pipeline's runs depend on: the file's and that of the file it names as `base`.
std::string pipelineFilesText(const std::string& pipeline);

/// CRC-32 of `text` as 8 hex digits.
std::string crcHex(const std::string& text);

}  // namespace semesh::cli
