// `semesh batch LIST`: one pipeline over many recordings, each run in its own process and
// folder (OUT/<name>), with a table of what each run wrote (scans, real-time factor, mesh
// size, memory, warnings). Finished runs whose inputs did not change are reused; on Slurm
// the runs are one job array and the table a collect job, as for `semesh ablate`.
#include <atomic>
#include <cstdio>
#include <memory>
#include <mutex>
#include <thread>

#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>

#include "batch_list.hpp"
#include "child_run.hpp"
#include "commands.hpp"
#include "slurm_jobs.hpp"
#include "semesh/errors.hpp"
#include "semesh/host/config.hpp"
#include "semesh/host/pipeline.hpp"
#include "semesh/util/atomic_file.hpp"

namespace fs = boost::filesystem;

namespace semesh::cli {

namespace {

/// Runs `body` with the list's folder as the working directory (where relative paths in
/// the runs' settings resolve, as they do for the runs themselves).
template <typename Body>
void inListFolder(const BatchList& l, Body body) {
  const fs::path here = fs::current_path();
  fs::current_path(l.dir);
  try {
    body();
  } catch (...) {
    fs::current_path(here);
    throw;
  }
  fs::current_path(here);
}

/// Every run's pipeline as `validate --skip-inputs` checks it, before anything runs: a
/// variable the pipeline does not define, a typo in a --set, fail here and not N times.
void checkRuns(const BatchList& l) {
  PluginRegistry registry;
  inListFolder(l, [&] {
    for (const BatchRun& r : l.runs) {
      try {
        checkPipelineConfig(loadPipelineConfig(l.pipeline, batchRunSettings(l, r)), registry);
      } catch (const ConfigError& e) {
        throw ConfigError(e.where(), e.message() + " (run '" + r.name + "' of " + l.file + ")");
      }
    }
  });
}

/// The figures a batch table shows of one run, from its report.json.
nlohmann::json runFigures(const std::string& dir) {
  const auto report = nlohmann::json::parse(readWholeFile(dir + "/report.json"), nullptr, false);
  if (report.is_discarded()) return {{"error", "the run wrote no readable report.json, see " + dir + "/run.log"}};
  nlohmann::json f = {{"scans", report.value("scans", 0)},
                      {"scans_dropped", report.contains("scans_dropped") ? report["scans_dropped"].value("total", 0) : 0},
                      {"recording_s", report.value("recording_seconds", 0.0)},
                      {"run_wall_s", report.value("wall_seconds", 0.0)},
                      {"real_time_factor", report.value("real_time_factor", 0.0)},
                      {"peak_rss_mib", report.value("peak_rss_bytes", 0.0) / (1024.0 * 1024.0)},
                      {"warnings", report.contains("warnings") ? report["warnings"].size() : 0},
                      {"partial", report.value("partial", false)}};
  if (report.contains("mesh")) {
    f["vertices"] = report["mesh"].value("vertices", 0);
    f["faces"] = report["mesh"].value("faces", 0);
  }
  return f;
}

nlohmann::json currentResult(const BatchList& l, const std::string& out, const BatchRun& r) {
  const std::string file = batchResultFile(out, r);
  if (!fs::exists(file)) return nullptr;
  const auto old = nlohmann::json::parse(readWholeFile(file), nullptr, false);
  if (old.is_discarded() || old.value("fingerprint", "") != batchFingerprint(l, r)) return nullptr;
  return old;
}

/// One run of the list, unless it finished with these inputs before (then `reused`); its
/// result is written beside it.
nlohmann::json runTask(const BatchList& l, const std::string& out, const BatchRun& run, bool& reused) {
  const nlohmann::json old = currentResult(l, out, run);
  reused = !old.is_null() && !old.contains("error");
  if (reused) return old;
  const std::string dir = batchRunDir(out, run);
  nlohmann::json r = {{"name", run.name}, {"recording", run.recording}};
  try {
    const ChildRun child = runPipelineChild(l.dir, l.pipeline, dir, batchRunSettings(l, run));
    r["wall_s"] = child.wall_s;
    r["exit_code"] = child.exit_code;
    if (child.interrupted) {
      r["interrupted"] = true;
      r["error"] = "stopped by Ctrl-C; what it had built is in " + dir + ", the next batch runs it again";
    } else if (child.exit_code != 0) {
      r["error"] = "semesh run failed (exit " + std::to_string(child.exit_code) + "), see " + dir + "/run.log";
    } else {
      r.update(runFigures(dir));
    }
  } catch (const std::exception& e) {
    r["error"] = e.what();
  }
  r["fingerprint"] = batchFingerprint(l, run);
  writeFileAtomically(batchResultFile(out, run), r.dump(2) + "\n");
  return r;
}

void printRunLine(const BatchRun& run, const nlohmann::json& r, bool reused) {
  if (reused) std::printf("  %s: up to date\n", run.name.c_str());
  else if (r.contains("error"))
    std::printf("  %s: %s: %s\n", run.name.c_str(), r.value("interrupted", false) ? "INTERRUPTED" : "FAILED", r["error"].get<std::string>().c_str());
  else
    std::printf("  %s: %d scans, %.2fx real time, %lld triangles, %.0f s\n", run.name.c_str(), r["scans"].get<int>(),
                r["real_time_factor"].get<double>(), r.value("faces", 0LL), r["wall_s"].get<double>());
  std::fflush(stdout);
}

/// OUT/batch.md and batch.csv: one line a run, then the totals.
void writeSummary(const BatchList& l, const std::string& out, const std::vector<nlohmann::json>& results) {
  AtomicFile csv_file(out + "/batch.csv", false);
  std::ostream& csv = csv_file.stream();
  csv << "name,recording,status,scans,scans_dropped,recording_s,run_wall_s,real_time_factor,vertices,faces,peak_rss_mib,warnings,error\n";
  std::string md = "# Batch: " + fs::path(l.file).filename().string() + "\n\nPipeline `" + l.pipeline + "`";
  if (!l.set.empty()) {
    md += " with";
    for (const auto& s : l.set) md += " `" + s + "`";
  }
  md += "; each run's output is in its folder beside this file.\n\n"
        "| Run | Status | Scans | Recording s | Wall s | Real time | Triangles | Peak RSS MiB | Warnings |\n"
        "|---|---|---|---|---|---|---|---|---|\n";
  int done = 0, failed = 0, interrupted = 0;
  double recorded = 0, wall = 0;
  for (const auto& r : results) {
    const std::string err = r.value("error", "");
    const bool ok = err.empty();
    const std::string status = ok ? (r.value("partial", false) ? "partial" : "done") : (r.value("interrupted", false) ? "interrupted" : "failed");
    done += ok;
    failed += status == "failed";
    interrupted += status == "interrupted";
    char line[512];
    if (ok) {
      recorded += r["recording_s"].get<double>();
      wall += r["run_wall_s"].get<double>();
      std::snprintf(line, sizeof line, "| %s | %s | %d | %.1f | %.1f | %.2fx | %lld | %.0f | %zu |\n", r["name"].get<std::string>().c_str(), status.c_str(),
                    r["scans"].get<int>(), r["recording_s"].get<double>(), r["run_wall_s"].get<double>(), r["real_time_factor"].get<double>(),
                    r.value("faces", 0LL), r["peak_rss_mib"].get<double>(), r["warnings"].get<std::size_t>());
      md += line;
    } else {
      md += "| " + r["name"].get<std::string>() + " | " + status + ": " + err + " | | | | | | | |\n";
    }
    csv << r["name"].get<std::string>() << ",\"" << r.value("recording", "") << "\"," << status;
    for (const char* k : {"scans", "scans_dropped", "recording_s", "run_wall_s", "real_time_factor", "vertices", "faces", "peak_rss_mib", "warnings"})
      csv << ',' << (ok && r.contains(k) ? r[k].dump() : "");
    csv << ",\"" << err << "\"\n";
  }
  char total[256];
  std::snprintf(total, sizeof total, "\n%d of %zu runs done, %d failed, %d interrupted; %.1f s recorded, meshed in %.1f s of run time (%.2fx real time).\n",
                done, results.size(), failed, interrupted, recorded, wall, wall > 0 ? recorded / wall : 0.0);
  md += total;
  csv_file.commit();
  writeFileAtomically(out + "/batch.md", md);
}

int batchLocal(const BatchList& l, const std::string& out, int jobs) {
  if (jobs <= 0) jobs = l.jobs > 0 ? l.jobs : 1;
  std::vector<nlohmann::json> results(l.runs.size());
  std::vector<bool> finished(l.runs.size(), false);
  std::atomic<std::size_t> next{0};
  std::atomic<int> reused_runs{0}, ran{0}, failed{0};
  std::mutex print;
  std::atomic<bool> interrupted{false};
  const InterruptForwarding forwarding;
  auto worker = [&] {
    for (std::size_t k = next++; k < l.runs.size() && !InterruptForwarding::requested() && !interrupted; k = next++) {
      bool reused = false;
      results[k] = runTask(l, out, l.runs[k], reused);
      finished[k] = true;
      if (results[k].value("interrupted", false)) interrupted = true;  // a run stopped by a signal to it alone
      ++(reused ? reused_runs : ran);
      if (results[k].contains("error") && !results[k].value("interrupted", false)) ++failed;
      std::lock_guard<std::mutex> lock(print);
      printRunLine(l.runs[k], results[k], reused);
    }
  };
  std::printf("semesh batch: %zu runs of %s, %d at a time -> %s\n", l.runs.size(), fs::path(l.pipeline).filename().string().c_str(), jobs, out.c_str());
  std::fflush(stdout);
  std::vector<std::thread> pool;
  for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
  for (auto& th : pool) th.join();
  if (InterruptForwarding::requested()) interrupted = true;
  std::size_t not_started = 0, stopped = 0;
  for (std::size_t k = 0; k < l.runs.size(); ++k) {
    if (finished[k]) {
      stopped += results[k].value("interrupted", false);
      continue;
    }
    ++not_started;
    results[k] = {{"name", l.runs[k].name}, {"recording", l.runs[k].recording}, {"interrupted", true}, {"error", "not started (the batch was interrupted)"}};
  }
  writeSummary(l, out, results);
  std::printf("ran %d, reused %d, failed %d", ran.load(), reused_runs.load(), failed.load());
  if (interrupted) std::printf("; interrupted: %zu stopped, %zu not started", stopped, not_started);
  std::printf("; wrote %s/batch.md and batch.csv\n", out.c_str());
  if (interrupted) return kInterrupted;
  return failed ? kFailed : kOk;
}

int batchTask(const BatchList& l, const std::string& out, std::size_t index) {
  if (index >= l.runs.size())
    throw ConfigError(SourceLocation{"--task", -1, -1, ""}, "the list has " + std::to_string(l.runs.size()) + " runs; there is no run " + std::to_string(index));
  bool reused = false;
  const nlohmann::json r = runTask(l, out, l.runs[index], reused);
  printRunLine(l.runs[index], r, reused);
  return r.contains("error") ? kFailed : kOk;
}

int batchCollect(const BatchList& l, const std::string& out) {
  std::vector<nlohmann::json> results;
  int failed = 0;
  for (std::size_t k = 0; k < l.runs.size(); ++k) {
    nlohmann::json r = currentResult(l, out, l.runs[k]);
    if (r.is_null())
      r = {{"name", l.runs[k].name}, {"recording", l.runs[k].recording},
           {"error", "no result: the run did not finish (its log: " + slurmTaskLog(out, k) + ")"}};
    failed += r.contains("error");
    results.push_back(r);
  }
  writeSummary(l, out, results);
  std::printf("collected %zu runs, %d failed; wrote %s/batch.md and batch.csv\n", results.size(), failed, out.c_str());
  return failed ? kFailed : kOk;
}

struct BatchArgs {
  std::string list, out = "batch_out";
  BatchCommandLine given;
  int jobs = 0;
  bool check = false;
  ExecutorArgs run;
};

/// The task and collect jobs' command: this list with the same command-line additions.
std::string batchCommand(const BatchArgs& a, const std::string& out) {
  std::string cmd = shellQuote(fs::read_symlink("/proc/self/exe").string()) + " batch " + shellQuote(fs::absolute(a.list).lexically_normal().string()) +
                    " --out " + shellQuote(out);
  if (!a.given.pipeline.empty()) cmd += " --pipeline " + shellQuote(fs::absolute(a.given.pipeline).lexically_normal().string());
  if (!a.given.variable.empty()) cmd += " --variable " + shellQuote(a.given.variable);
  for (const auto& s : a.given.set) cmd += " --set " + shellQuote(s);
  return cmd;
}

int batchOnSlurm(const BatchArgs& a, const BatchList& l, const std::string& out) {
  const nlohmann::json previous = readSlurmSubmission(out);
  std::vector<SlurmTask> specs;
  std::vector<std::size_t> submit;
  std::size_t done = 0, failed = 0;
  for (std::size_t k = 0; k < l.runs.size(); ++k) {
    const BatchRun& run = l.runs[k];
    specs.push_back({k, run.name, "", batchRunDir(out, run), batchResultFile(out, run), batchFingerprint(l, run)});
    const nlohmann::json r = currentResult(l, out, run);
    const bool is_done = !r.is_null() && !r.contains("error"), is_failed = !r.is_null() && r.contains("error");
    done += is_done;
    failed += is_failed;
    if (is_failed && !a.run.resubmit_failed)
      std::printf("  %s: failed in job %s: %s\n%s", run.name.c_str(), submittedJob(previous, k).c_str(), r["error"].get<std::string>().c_str(),
                  tailOfFile(failureLog(out, specs.back()), 5).c_str());
    if (a.run.resubmit_failed ? is_failed : r.is_null()) submit.push_back(k);
  }
  if (failed && !a.run.resubmit_failed) std::printf("%zu failed runs are not submitted again; --resubmit-failed submits them\n", failed);
  if (submit.empty()) {
    std::printf("nothing to submit: %zu of %zu runs are done%s\n", done, l.runs.size(), failed ? "" : "; collecting here");
    return failed ? kFailed : batchCollect(l, out);
  }
  const std::string common = batchCommand(a, out);
  const SlurmSubmission sub = submitToSlurm(out, {"batch", fs::absolute(a.list).lexically_normal().string()}, specs, submit,
                                            common + " --task \"$SLURM_ARRAY_TASK_ID\"", common + " --collect", a.run.slurm);
  if (a.run.slurm.dry_run) return kOk;
  std::printf("submitted %zu of %zu runs as job array %s (%zu done already), collect job %s after it; scripts and logs in %s/slurm;\n"
              "  semesh batch --status %s\n",
              submit.size(), l.runs.size(), sub.array_job.c_str(), done, sub.collect_job.c_str(), out.c_str(), out.c_str());
  return kOk;
}

int batch(const BatchArgs& a) {
  if (!a.run.status.empty()) return printSlurmStatus(fs::absolute(a.run.status).lexically_normal().string(), "batch.md");
  if (a.list.empty()) throw CLI::RequiredError("list");
  const BatchList l = readBatchList(a.list, a.given);
  const std::string out = fs::absolute(a.out).lexically_normal().string();
  if (a.run.task >= 0) return batchTask(l, out, static_cast<std::size_t>(a.run.task));
  if (a.run.collect) return batchCollect(l, out);
  checkRuns(l);
  if (a.check) {
    std::printf("%s: ok (%zu runs of %s; the recordings' contents were not read)\n", a.list.c_str(), l.runs.size(), l.pipeline.c_str());
    return kOk;
  }
  fs::create_directories(out);
  if (a.run.executor == "slurm") return batchOnSlurm(a, l, out);
  return batchLocal(l, out, a.jobs);
}

}  // namespace

void addBatchCommand(CLI::App& app, Action& action) {
  auto a = std::make_shared<BatchArgs>();
  CLI::App* cmd = app.add_subcommand(
      "batch",
      "run one pipeline on every recording of a list (each run in its own process and folder DIR/<name>), and write\n"
      "DIR/batch.md and batch.csv: scans, real-time factor, mesh size, memory and warnings of each run. Runs whose\n"
      "pipeline, settings and recording did not change since they finished are reused. --executor slurm hands the\n"
      "runs to Slurm as one job array and the table to a collect job after it (docs/cluster.md).");
  cmd->footer(kBatchHelp);
  cmd->add_option("list", a->list, "the list file")->type_name("LIST");
  cmd->add_option("--pipeline", a->given.pipeline, "the pipeline of every run (required for a text list; replaces a YAML list's)")
      ->type_name("PIPELINE.yaml");
  cmd->add_option("--variable", a->given.variable, "the pipeline variable each recording's path goes to (default: recording)")->type_name("NAME");
  addSetOption(*cmd, a->given.set, "an override of every run (after the list's own), repeatable");
  cmd->add_option("--out", a->out, "output folder")->capture_default_str()->type_name("DIR");
  cmd->add_option("--jobs", a->jobs, "local: runs at once (0: the list's jobs, else 1: each run uses every core)")->check(wholeIn(0, 1024))
      ->capture_default_str();
  cmd->add_flag("--check", a->check, "only check every run's pipeline and that each recording exists; run nothing");
  addExecutorOptions(*cmd, a->run, "the list");
  cmd->callback([&action, a] { action = [a] { return batch(*a); }; });
}

}  // namespace semesh::cli
