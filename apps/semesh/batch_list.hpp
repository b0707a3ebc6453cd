#pragma once
// The list of `semesh batch`: one pipeline, many recordings. Read from a YAML file (the
// pipeline, settings for every run, recordings with their own names and settings) or from
// a plain text file of recording paths, one a line (`ls -d /data/*/ > season.txt`).
#include <string>
#include <vector>

namespace semesh::cli {

/// The list file's formats, for --help.
extern const char* kBatchHelp;

struct BatchRun {
  std::string name;               ///< its output folder under --out
  std::string recording;          ///< absolute path, given to the pipeline as ${variable}; "" when only `set` says it
  std::vector<std::string> set;   ///< this recording's own overrides
  int line = 0;                   ///< where the list names it
};

struct BatchList {
  std::string file, dir;          ///< the list and its folder (relative paths resolve against it)
  std::string pipeline;           ///< absolute path
  std::string variable = "recording";  ///< the pipeline variable a recording's path goes to
  std::vector<std::string> set;   ///< overrides of every run (the list's, then the command line's)
  std::vector<BatchRun> runs;
  int jobs = 0;                   ///< the list's `jobs`, 0 when it has none
};

/// What the command line adds to the list: a pipeline (required for a text list, replaces
/// a YAML list's), a variable name and overrides for every run.
struct BatchCommandLine {
  std::string pipeline, variable;
  std::vector<std::string> set;
};

/// Reads and checks a list (errors name the file and line): a run needs a recording or a
/// `set`; names are unique; a recording named twice is an error.
BatchList readBatchList(const std::string& file, const BatchCommandLine& given);

/// The settings of one run, as passed to `semesh run`: vars.<variable>=<recording>, then
/// the list's and the run's overrides.
std::vector<std::string> batchRunSettings(const BatchList& list, const BatchRun& run);

/// What a run depends on: the pipeline files, its settings, the recording's size and
/// modification time, the semesh build. A finished run with the same fingerprint is reused.
std::string batchFingerprint(const BatchList& list, const BatchRun& run);

/// OUT/<name>: the run's folder; its result (batch_result.json) is written there too.
std::string batchRunDir(const std::string& out, const BatchRun& run);
std::string batchResultFile(const std::string& out, const BatchRun& run);

}  // namespace semesh::cli
