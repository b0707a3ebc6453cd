#include "slurm_jobs.hpp"

#include <cstdio>
#include <cstdlib>
#include <deque>
#include <fstream>
#include <iostream>
#include <sstream>

#include <boost/filesystem.hpp>

#include "commands.hpp"
#include "semesh/errors.hpp"
#include "semesh/util/atomic_file.hpp"

namespace fs = boost::filesystem;

namespace semesh::cli {

namespace {

struct Output {
  int code = -1;
  std::string text;
};

/// Runs a shell command, its stdout and stderr together.
Output capture(const std::string& cmd) {
  Output o;
  FILE* pipe = popen((cmd + " 2>&1").c_str(), "r");
  if (!pipe) return o;
  char buf[4096];
  while (std::size_t n = fread(buf, 1, sizeof buf, pipe)) o.text.append(buf, n);
  const int status = pclose(pipe);
  o.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
  return o;
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}

/// The #SBATCH header both scripts share.
std::string header(const std::string& name, const std::string& log, const SlurmOptions& o, int cpus) {
  std::ostringstream s;
  s << "#!/bin/bash\n#SBATCH --job-name=" << name << "\n#SBATCH --output=" << log << "\n#SBATCH --chdir=" << fs::current_path().string()
    << "\n#SBATCH --cpus-per-task=" << cpus << "\n";
  if (!o.partition.empty()) s << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.time.empty()) s << "#SBATCH --time=" << o.time << "\n";
  if (!o.mem.empty()) s << "#SBATCH --mem=" << o.mem << "\n";
  for (const auto& a : o.sbatch_args) s << "#SBATCH " << a << "\n";
  // The plugins a run loads are the ones this submission sees.
  if (const char* path = std::getenv("SEMESH_PLUGIN_PATH")) s << "export SEMESH_PLUGIN_PATH=" << shellQuote(path) << "\n";
  return s.str();
}

/// sbatch --parsable's job id ("123" or "123;cluster").
std::string submit(const std::string& args, const std::string& script) {
  const Output o = capture("sbatch --parsable " + args + " " + shellQuote(script));
  const std::string text = trim(o.text);
  if (o.code != 0 || text.empty() || text.find_first_not_of("0123456789;") != std::string::npos ||
      text.find_first_of("0123456789") != 0)
    throw DataError("sbatch", "submitting " + script + " failed (exit " + std::to_string(o.code) + "): " + text);
  return text.substr(0, text.find(';'));
}

std::string arrayList(const std::vector<std::size_t>& indices) {
  std::string s;
  for (std::size_t i : indices) s += (s.empty() ? "" : ",") + std::to_string(i);
  return s;
}

}  // namespace

std::string slurmTaskLog(const std::string& out, std::size_t index) {
  return out + "/slurm/logs/task_" + std::to_string(index) + ".log";
}

SlurmSubmission submitToSlurm(const std::string& out, const SlurmJobs& jobs, const std::vector<SlurmTask>& tasks,
                              const std::vector<std::size_t>& submit_indices, const std::string& task_command,
                              const std::string& collect_command, const SlurmOptions& o) {
  const std::string dir = out + "/slurm";
  fs::create_directories(dir + "/logs");
  const std::string tasks_script = dir + "/tasks.sbatch", collect_script = dir + "/collect.sbatch";
  const std::string array = arrayList(submit_indices), name = "semesh-" + jobs.command;
  writeFileAtomically(tasks_script, header(name, dir + "/logs/task_%a.log", o, o.cpus_per_task) +
                                        "# one array task per run of " + jobs.file + "; submitted as\n#   sbatch --array=" + array + " " +
                                        tasks_script + "\nexec " + task_command + "\n");
  writeFileAtomically(collect_script, header(name + "-collect", dir + "/logs/collect.log", o, 1) +
                                          "# the tables of all runs, once the array has ended; submitted as\n"
                                          "#   sbatch --dependency=afterany:ARRAY_JOB " + collect_script + "\nexec " + collect_command + "\n");
  SlurmSubmission sub;
  if (o.dry_run) {
    for (const std::string& f : {tasks_script, collect_script}) std::cout << "==> " << f << " <==\n" << readWholeFile(f) << "\n";
    std::cout << "dry run: nothing submitted (would be: sbatch --array=" << array << " " << tasks_script
              << ", then sbatch --dependency=afterany:<its job id> " << collect_script << ")\n";
    return sub;
  }
  sub.array_job = submit("--array=" + array, tasks_script);
  sub.collect_job = submit("--dependency=afterany:" + sub.array_job, collect_script);
  // What was submitted, for --status and for a later --resubmit-failed.
  nlohmann::json previous = readSlurmSubmission(out);
  std::map<std::size_t, std::string> job_of;
  if (!previous.is_null())
    for (const auto& t : previous["tasks"])
      if (t.contains("job")) job_of[t["index"].get<std::size_t>()] = t["job"].get<std::string>();
  for (std::size_t i : submit_indices) job_of[i] = sub.array_job + "_" + std::to_string(i);
  nlohmann::json j = {{"command", jobs.command}, {"file", jobs.file}, {"out", out}, {"array_job", sub.array_job},
                      {"collect_job", sub.collect_job}, {"submitted", submit_indices}, {"tasks", nlohmann::json::array()}};
  for (const SlurmTask& t : tasks) {
    nlohmann::json e = {{"index", t.index}, {"recording", t.recording}, {"variant", t.variant}, {"dir", t.dir},
                        {"result_file", t.result_file}, {"fingerprint", t.fingerprint}};
    if (job_of.count(t.index)) e["job"] = job_of[t.index];
    j["tasks"].push_back(e);
  }
  writeFileAtomically(dir + "/submission.json", j.dump(2) + "\n");
  return sub;
}

nlohmann::json readSlurmSubmission(const std::string& out) {
  const std::string file = out + "/slurm/submission.json";
  if (!fs::exists(file)) return nullptr;
  nlohmann::json j = nlohmann::json::parse(readWholeFile(file), nullptr, false);
  if (j.is_discarded() || !j.contains("tasks")) throw DataError(file, "is not a submission record semesh wrote");
  return j;
}

std::map<std::size_t, std::string> queuedArrayTasks(const std::string& array_job) {
  std::map<std::size_t, std::string> states;
  // -r lists every pending array task on a line of its own (else "12_[3-5]").
  const Output o = capture("squeue -h -r -j " + shellQuote(array_job) + " -o '%i %T'");
  if (o.code != 0) return states;  // the job has left the queue (squeue says "Invalid job id")
  std::istringstream in(o.text);
  for (std::string id, state; in >> id >> state;) {
    const auto us = id.find('_');
    if (us == std::string::npos) continue;
    try {
      states[std::stoul(id.substr(us + 1))] = state;
    } catch (const std::exception&) {
    }
  }
  return states;
}

std::string queuedJobState(const std::string& job) {
  const Output o = capture("squeue -h -j " + shellQuote(job) + " -o '%T'");
  return o.code == 0 ? trim(o.text) : "";
}

std::string tailOfFile(const std::string& path, int lines) {
  std::ifstream in(path);
  if (!in) return "";
  std::deque<std::string> last;
  for (std::string line; std::getline(in, line);) {
    last.push_back(line);
    if (static_cast<int>(last.size()) > lines) last.pop_front();
  }
  std::string s;
  for (const auto& l : last) s += "      " + l + "\n";
  return s;
}

void addExecutorOptions(CLI::App& cmd, ExecutorArgs& a, const std::string& runs_of) {
  cmd.add_option("--executor", a.executor, "local: this machine; slurm: a job array and a collect job (sbatch)")
      ->check(CLI::IsMember({"local", "slurm"}))->capture_default_str();
  cmd.add_option("--partition", a.slurm.partition, "slurm: the partition (default: the cluster's)");
  cmd.add_option("--time", a.slurm.time, "slurm: time limit of each run, e.g. 1:00:00");
  cmd.add_option("--cpus-per-task", a.slurm.cpus_per_task, "slurm: cores of each run")->check(wholeIn(1, 1024))->capture_default_str();
  cmd.add_option("--mem", a.slurm.mem, "slurm: memory of each run, e.g. 8G");
  cmd.add_option("--sbatch-arg", a.slurm.sbatch_args, "slurm: a further sbatch option for both jobs, e.g. --account=lab (repeatable)")
      ->allow_extra_args(false);
  cmd.add_flag("--dry-run", a.slurm.dry_run, "slurm: write the job scripts to DIR/slurm and print them; submit nothing");
  cmd.add_flag("--resubmit-failed", a.resubmit_failed, "slurm: submit the failed runs again (and only them)");
  cmd.add_option("--status", a.status, "what Slurm and the output folders say of each run of DIR (pending, running, done, failed)")
      ->type_name("DIR");
  cmd.add_option("--task", a.task, "run one run of " + runs_of + " (what each Slurm array task does)")->group("");
  cmd.add_flag("--collect", a.collect, "write the tables from the runs on disk (what the collect job does)")->group("");
}

std::string failureLog(const std::string& out, const SlurmTask& task) {
  const std::string run_log = task.dir + "/run.log";
  return fs::exists(run_log) ? run_log : slurmTaskLog(out, task.index);
}

std::string submittedJob(const nlohmann::json& submission, std::size_t index) {
  if (submission.is_null() || submission["tasks"].size() <= index || !submission["tasks"][index].contains("job")) return "?";
  return submission["tasks"][index]["job"];
}

int printSlurmStatus(const std::string& out, const std::string& summary) {
  const nlohmann::json sub = readSlurmSubmission(out);
  if (sub.is_null()) throw DataError(out, "has no slurm/submission.json: nothing was submitted to Slurm for this folder");
  const std::map<std::size_t, std::string> queued = queuedArrayTasks(sub["array_job"]);
  std::map<std::string, int> counts;
  std::printf("%s: job array %s, collect job %s\n", out.c_str(), sub["array_job"].get<std::string>().c_str(),
              sub["collect_job"].get<std::string>().c_str());
  for (const auto& t : sub["tasks"]) {
    SlurmTask task;
    task.index = t["index"];
    task.dir = t["dir"];
    // Submissions of before the record named the result file were all ablations'.
    task.result_file = t.value("result_file", task.dir + "/ablate_result.json");
    const std::string variant = t.value("variant", "");
    const auto r = fs::exists(task.result_file) ? nlohmann::json::parse(readWholeFile(task.result_file), nullptr, false) : nlohmann::json();
    const bool current = r.is_object() && r.value("fingerprint", "") == t["fingerprint"].get<std::string>();
    std::string state, detail;
    if (queued.count(task.index)) state = queued.at(task.index) == "RUNNING" ? "running" : "pending";
    else if (current && !r.contains("error")) state = "done";
    else if (current || t.contains("job")) {
      state = "failed";
      detail = (current ? r["error"].get<std::string>() : "no result (the task ended without one)") + "\n" + tailOfFile(failureLog(out, task), 5);
    } else state = "not submitted";
    ++counts[state];
    std::printf("  %-4zu %-12s %s%s%s%s%s\n", task.index, t.value("job", std::string("-")).c_str(), t["recording"].get<std::string>().c_str(),
                variant.empty() ? "" : " / ", variant.c_str(), ("  " + state).c_str(), detail.empty() ? "" : (": " + detail).c_str());
    if (!detail.empty() && detail.back() != '\n') std::printf("\n");
  }
  const std::string collect = queuedJobState(sub["collect_job"]);
  std::printf("runs:");
  for (const auto& [state, n] : counts) std::printf(" %d %s", n, state.c_str());
  std::printf("; collect job: %s\n", collect.empty() ? (fs::exists(out + "/" + summary) ? "done (" + summary + " written)" : "ended without " + summary).c_str()
                                                     : ("waiting (" + collect + ")").c_str());
  return kOk;
}

}  // namespace semesh::cli
