#pragma once
// Handing many runs to Slurm (an ablation grid, a batch of recordings): job scripts
// written to OUT/slurm/ (a user may read and submit them by hand), a job array with one
// task per run, and a collect job that depends on it; and reading back what Slurm and the
// output folders say. semesh keeps no scheduler of its own: sbatch and squeue are called
// as a user would call them.
#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace CLI {
class App;
}

namespace semesh::cli {

struct SlurmOptions {
  std::string partition, time, mem;  ///< "" = the cluster's default
  int cpus_per_task = 2;
  std::vector<std::string> sbatch_args;  ///< passed on as further #SBATCH lines
  bool dry_run = false;                  ///< write and print the scripts, submit nothing
};

/// What the options of the executors set (shared by `ablate` and `batch`).
struct ExecutorArgs {
  std::string executor = "local";
  std::string status;      ///< --status DIR
  bool resubmit_failed = false;
  long task = -1;          ///< --task N: one run, as an array task does
  bool collect = false;    ///< --collect: the tables from the runs on disk, as the collect job does
  SlurmOptions slurm;
};

/// --executor, the Slurm options, --status, and the hidden --task / --collect the job
/// scripts call; `runs_of` says whose runs they are ("the grid", "the list").
void addExecutorOptions(CLI::App& cmd, ExecutorArgs& args, const std::string& runs_of);

/// One run as the scripts and the status know it.
struct SlurmTask {
  std::size_t index = 0;  ///< the array index (the task's place in the grid or list)
  std::string recording, variant;  ///< variant "" for a batch's runs
  std::string dir;                 ///< the run's folder (its run.log is there)
  std::string result_file;         ///< what the task writes when it ends, with `fingerprint` (and `error` when it failed)
  std::string fingerprint;
};

/// What the jobs are called and which command wrote them ("ablate", "batch"): the job
/// names are semesh-<command> and semesh-<command>-collect.
struct SlurmJobs {
  std::string command;
  std::string file;  ///< the grid or list file the tasks read
};

struct SlurmSubmission {
  std::string array_job, collect_job;  ///< job ids; "" when not submitted (dry run)
};

/// OUT/slurm/logs/task_<index>.log: what the array task printed.
std::string slurmTaskLog(const std::string& out, std::size_t index);

/// Writes OUT/slurm/tasks.sbatch and collect.sbatch, running `task_command` (which reads
/// the array index from $SLURM_ARRAY_TASK_ID) and `collect_command`; unless dry_run,
/// submits the array over `submit` and the collect job with --dependency=afterany on it,
/// and records the submission in OUT/slurm/submission.json (with `tasks`, all of the
/// grid's or list's, and the job ids of earlier submissions kept for the tasks not
/// resubmitted). Throws DataError naming sbatch and its output when a submission fails.
SlurmSubmission submitToSlurm(const std::string& out, const SlurmJobs& jobs, const std::vector<SlurmTask>& tasks,
                              const std::vector<std::size_t>& submit, const std::string& task_command,
                              const std::string& collect_command, const SlurmOptions& options);

/// OUT/slurm/submission.json, or null when there is none.
nlohmann::json readSlurmSubmission(const std::string& out);

/// The queue state (PENDING, RUNNING, ...) of each of a job array's tasks still queued.
std::map<std::size_t, std::string> queuedArrayTasks(const std::string& array_job);
/// The queue state of one job, "" when it has left the queue.
std::string queuedJobState(const std::string& job);

/// The last `lines` lines of a text file ("" when it cannot be read).
std::string tailOfFile(const std::string& path, int lines);

/// The log that says most about a failed task: the run's own run.log, else the array task's.
std::string failureLog(const std::string& out, const SlurmTask& task);

/// The job id a task of an earlier submission ran in ("?" when none is recorded).
std::string submittedJob(const nlohmann::json& submission, std::size_t index);

/// `--status DIR`: each run of OUT's submission as Slurm and its folder say (pending,
/// running, done, failed with its error and log tail), and the collect job's state
/// (`summary` is the file it writes: results.md, batch.md).
int printSlurmStatus(const std::string& out, const std::string& summary);

}  // namespace semesh::cli
