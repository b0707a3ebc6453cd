#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <limits>
#include <queue>
#include <sstream>
#include <thread>

#include <boost/filesystem.hpp>
#include <Eigen/Geometry>

#include "event_reader.hpp"
#include "progress.hpp"
#include "scan_processor.hpp"
#include "thread_clock.hpp"
#include "semesh/log.hpp"
#include "semesh/host/map_io.hpp"
#include "semesh/util/mesh_export.hpp"
#include "semesh/host/pipeline.hpp"
#include "semesh/util/trajectory.hpp"
#include "semesh/util/atomic_file.hpp"
#include "semesh/util/malloc_tuning.hpp"

namespace semesh {

namespace fs = boost::filesystem;

namespace {

using detail::QueuedEvent;

struct LaterFirst {
  bool operator()(const QueuedEvent& a, const QueuedEvent& b) const {
    const Timestamp ta = stampOf(a.event), tb = stampOf(b.event);
    return ta != tb ? ta > tb : a.sequence > b.sequence;
  }
};

/// Time span [first, last] of a scan's points.
std::pair<Timestamp, Timestamp> scanSpan(const LidarScan& s) {
  std::int32_t lo = 0, hi = 0;
  bool first = true;
  for (const auto& p : s.cloud->points) {
    if (first) {
      lo = hi = p.t_ns;
      first = false;
    }
    lo = std::min(lo, p.t_ns);
    hi = std::max(hi, p.t_ns);
  }
  return {s.stamp + lo, s.stamp + hi};
}

/// Drops NaN / inf points, so that every stage may assume finite coordinates.
std::size_t dropNonFinite(LidarCloud& cloud) {
  const std::size_t before = cloud.size();
  auto& pts = cloud.points;
  pts.erase(std::remove_if(pts.begin(), pts.end(),
                           [](const LidarPoint& p) { return !std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z); }),
            pts.end());
  cloud.width = static_cast<std::uint32_t>(pts.size());
  cloud.height = 1;
  cloud.is_dense = true;
  return before - pts.size();
}

/// Restores timestamp order within a window, holds scans until the camera frames around
/// them have arrived, and feeds the ScanProcessor.
class Scheduler {
 public:
  Scheduler(Pipeline& p, RunReport& report, detail::ScanProcessor& proc)
      : p_(p), report_(report), proc_(proc), window_(fromSeconds(p.config.run.camera_window_s)),
        reorder_(fromSeconds(p.config.run.reorder_window_s)) {}

  void push(QueuedEvent e) {
    newest_ = std::max(newest_, stampOf(e.event));
    heap_.push(std::move(e));
    // Hold events until the recording has moved `reorder` past them (bounded in count too).
    while (!heap_.empty() && (stampOf(heap_.top().event) <= newest_ - reorder_ || heap_.size() > kMaxHeld)) popOne();
  }
  void drain() {
    while (!heap_.empty()) popOne();
    while (!pending_.empty()) processFront();
  }
  Timestamp firstStamp() const { return first_stamp_; }
  /// How far behind the newest stamp the latest scan dropped as late arrived (0: none).
  Timestamp maxLatenessOfDroppedScans() const { return max_dropped_lateness_; }
  Timestamp lastStamp() const { return last_stamp_; }
  bool started() const { return started_; }

 private:
  struct PendingScan {
    LidarScan scan;
    Timestamp begin, end;
  };

  void popOne() {
    QueuedEvent e = heap_.top();
    heap_.pop();
    dispatch(std::move(e));
  }

  void dispatch(QueuedEvent e) {
    const Timestamp t = stampOf(e.event);
    const bool late = started_ && t < last_stamp_;
    if (!started_) first_stamp_ = t;
    started_ = true;
    if (late) report_.count("pipeline.events_out_of_order");
    last_stamp_ = std::max(last_stamp_, t);
    if (auto* imu = std::get_if<ImuSample>(&e.event)) {
      if (!imu->gyro.allFinite() || !imu->accel.allFinite()) {
        // One NaN sample fed to a filter poisons every pose after it.
        report_.count("pipeline.imu_nonfinite_skipped");
        report_.warnOnce("imu_nonfinite", "IMU samples with NaN or infinite rates were skipped (see report counters)");
      } else if (have_imu_ && imu->stamp <= last_imu_) {
        report_.count(imu->stamp == last_imu_ ? "pipeline.imu_duplicate_stamps_skipped" : "pipeline.imu_out_of_order_skipped");
        report_.warnOnce("imu_order", "IMU samples with repeated or decreasing stamps were skipped (see report counters)");
      } else {
        have_imu_ = true;
        last_imu_ = imu->stamp;
        StageTimer timer(report_, "odometry");
        p_.odometry->addImu(*imu);
      }
    } else if (auto* frame = std::get_if<CameraFrame>(&e.event)) {
      frames_.push_back(LabelledFrame{std::move(*frame), std::move(e.mask)});
    } else if (auto* scan = std::get_if<LidarScan>(&e.event)) {
      if (!scan->cloud) scan->cloud = std::make_shared<LidarCloud>();
      if (const std::size_t dropped = dropNonFinite(*scan->cloud)) report_.count("pipeline.points_dropped_nonfinite", static_cast<std::int64_t>(dropped));
      if (scan->cloud->empty()) {
        report_.count("pipeline.scans_empty_skipped");
        report_.warnOnce("empty_scan", "scans without any valid point were skipped (see report counters)");
      } else {
        const auto span = scanSpan(*scan);
        if (have_scan_ && span.second <= last_scan_end_) {
          // A later scan has already gone to the odometry, which cannot go back in time:
          // the scan is dropped, and the run's summary says by how much a wider
          // run.reorder_window would have kept it.
          report_.count("pipeline.scans_dropped_late");
          max_dropped_lateness_ = std::max(max_dropped_lateness_, newest_ - scan->stamp);
        } else {
          have_scan_ = true;
          last_scan_end_ = span.second;
          pending_.push_back(PendingScan{std::move(*scan), span.first, span.second});
        }
      }
    }
    while (!pending_.empty() && last_stamp_ >= pending_.front().end + window_) processFront();
  }

  void processFront() {
    PendingScan ps = std::move(pending_.front());
    pending_.pop_front();
    std::vector<LabelledFrame> near;
    for (const auto& f : frames_)
      if (f.frame.stamp >= ps.begin - window_ && f.frame.stamp <= ps.end + window_) near.push_back(f);
    proc_.process(ps.scan, near);
    // Frames older than the next scan's window can no longer label anything.
    const Timestamp keep_from = (pending_.empty() ? ps.end : pending_.front().begin) - window_;
    while (!frames_.empty() && frames_.front().frame.stamp < keep_from) frames_.pop_front();
  }

  Pipeline& p_;
  RunReport& report_;
  detail::ScanProcessor& proc_;
  static constexpr std::size_t kMaxHeld = 200000;
  Timestamp window_, reorder_;
  Timestamp newest_ = std::numeric_limits<Timestamp>::min();
  std::priority_queue<QueuedEvent, std::vector<QueuedEvent>, LaterFirst> heap_;
  std::deque<PendingScan> pending_;
  std::deque<LabelledFrame> frames_;
  bool started_ = false, have_imu_ = false, have_scan_ = false;
  Timestamp first_stamp_ = 0, last_stamp_ = 0, last_imu_ = 0, last_scan_end_ = 0, max_dropped_lateness_ = 0;
};

/// Why scans did not reach the map, from the counters the stages keep: one object in
/// report.json ("scans_dropped") and one warning line, so that a drop is never only a counter.
void reportDroppedScans(RunReport& report, const RunSettings& run, Timestamp max_lateness, std::size_t integrated) {
  struct Reason {
    const char* counter;
    const char* key;
    const char* text;
  };
  static const Reason kReasons[] = {
      {"pipeline.scans_dropped_late", "late", "arrived after a later scan"},
      {"pipeline.scans_empty_skipped", "empty", "had no valid point"},
      {"odometry.scans_without_pose", "without_pose", "got no pose from the odometry"},
      {"odometry.scans_with_nonfinite_pose_skipped", "nonfinite_pose", "got a non-finite pose"},
  };
  // The odometry's own reasons for giving no pose (a part of "without_pose").
  static const Reason kNoPoseReasons[] = {
      {"odometry.scans_outside_imu_span", "outside_imu_span", "lay outside the IMU samples' time span"},
      {"odometry.scans_outside_trajectory", "outside_trajectory", "lay outside the trajectory file"},
      {"odometry.scans_during_initialization", "during_initialization", "came while the odometry initialised"},
  };
  nlohmann::json dropped = nlohmann::json::object();
  std::int64_t total = 0;
  std::string text;
  auto add = [&](const Reason& r, bool counts_to_total) {
    const std::int64_t n = report.counter(r.counter);
    if (n == 0) return;
    dropped[r.key] = n;
    if (counts_to_total) total += n;
    text += (text.empty() ? "" : "; ") + std::to_string(n) + " " + r.text;
    if (std::string(r.key) == "late") {
      const double late_s = toSeconds(max_lateness);
      dropped["late_by_up_to_s"] = late_s;
      dropped["reorder_window_s"] = run.reorder_window_s;
      std::ostringstream hint;
      hint << std::fixed << std::setprecision(2) << " (stored up to " << late_s << " s late, past run.reorder_window "
           << run.reorder_window_s << " s; ";
      const double widen = std::ceil((late_s + 0.01) * 100) / 100;
      if (widen <= kMaxReorderWindowS)
        hint << "--set run.reorder_window=" << widen << " keeps them)";
      else
        hint << "more than the window can hold (" << kMaxReorderWindowS << " s): a stamp that far off is more likely wrong)";
      text += hint.str();
    }
  };
  for (const auto& r : kReasons) add(r, true);
  for (const auto& r : kNoPoseReasons) add(r, false);
  dropped["total"] = total;
  report.set("scans_dropped", dropped);
  // The scans an odometry needs to initialise are part of every healthy run: recorded, but
  // only worth a warning beside another reason.
  if (total > report.counter("odometry.scans_during_initialization"))
    report.warnOnce("scans_dropped", std::to_string(total) + " of " + std::to_string(total + static_cast<std::int64_t>(integrated)) +
            " scans did not reach the map: " + text);
}

/// The exporters' files and trajectory.tum (each written whole, then put in place).
void exportOutputs(Pipeline& p, const detail::ScanProcessor& proc, const std::string& out_dir, RunReport& report) {
  ExportInput in;
  if (p.mesher) {
    StageTimer t(report, "mesher");  // the blocks' pieces are welded when first asked for
    in.mesh = &p.mesher->mesh();
  }
  in.map = proc.map();
  in.trajectory = &proc.trajectory();
  in.out_dir = out_dir;
  // Each exporter writes its own files from the same finished mesh, so with
  // run.overlap_stages they run side by side (the end of a run is otherwise one busy core).
  // Every exporter finishes before the first failure is rethrown: one exporter's failure
  // does not cost the others' files.
  StageTimer t(report, "exporters");
  std::vector<std::exception_ptr> failures(p.exporters.size());
  auto write = [&](std::size_t i) {
    try {
      p.exporters[i]->write(in);
    } catch (...) {
      failures[i] = std::current_exception();
    }
  };
  std::vector<std::thread> beside;
  for (std::size_t i = 1; i < p.exporters.size(); ++i) {
    if (p.config.run.overlap_stages) beside.emplace_back(write, i);
    else write(i);
  }
  if (!p.exporters.empty()) write(0);
  for (auto& th : beside) th.join();
  writeTumTrajectory((fs::path(out_dir) / "trajectory.tum").string(), proc.trajectory());  // a failed export keeps it too
  for (const auto& f : failures)
    if (f) std::rethrow_exception(f);
}

void finishStages(Pipeline& p, RunReport& report) {
  auto fin = [](auto& stage) {
    if (stage) stage->finish();
  };
  fin(p.source);
  fin(p.odometry);
  fin(p.masks);
  for (auto& f : p.filters) fin(f);
  fin(p.transfer);
  fin(p.integrator);
  fin(p.uncertainty);
  {
    StageTimer t(report, "mesher");  // a mesher that meshes once at the end does it here
    fin(p.mesher);
  }
  for (auto& o : p.observers) fin(o);  // a viewer shows the last blocks; it may still hold its window later
}

void startStages(Pipeline& p, RunReport& r) {
  auto go = [&](auto& stage) {
    if (stage) stage->start(r);
  };
  go(p.source);
  go(p.odometry);
  go(p.masks);
  for (auto& f : p.filters) go(f);
  go(p.transfer);
  go(p.integrator);
  go(p.uncertainty);
  go(p.mesher);
  for (auto& e : p.exporters) go(e);
  for (auto& o : p.observers) go(o);
}

}  // namespace

void runPipeline(Pipeline& p, const RunOptions& options, RunResult& result) {
  RunReport& report = result.report;
  const auto wall_start = std::chrono::steady_clock::now();
  const double main_cpu_start = detail::threadCpuSeconds(), process_cpu_start = detail::processCpuSeconds();
  fs::create_directories(options.out_dir);
  for (auto& e : p.exporters) e->prepare(options.out_dir);  // fail now, not after an hour
  if (!options.save_map.empty()) prepareOutputFile("", options.save_map);
  startStages(p, report);

  detail::ScanProcessor proc(p, report);
  proc.setStopRequest(options.interrupt);
  MapFileInfo map_info;
  map_info.classes = p.config.classes;
  map_info.written_by = std::string("semesh ") + SEMESH_LIBRARY_VERSION;
  if (!options.load_map.empty()) {
    MapFileInfo loaded;
    proc.adoptMap(loadMap(options.load_map, &loaded), options.load_map);
    map_info.scans = loaded.scans;
    report.set("map_loaded", {{"file", options.load_map}, {"blocks", loaded.blocks}, {"scans", loaded.scans}});
    logInfo("continuing from " + options.load_map + " (" + std::to_string(loaded.blocks) + " blocks, " + std::to_string(loaded.scans) + " scans)");
  }
  if (!options.save_map.empty() && options.save_map_every > 0) proc.saveEvery(options.save_map_every, options.save_map, map_info);
  Scheduler scheduler(p, report, proc);
  detail::EventReader reader(p, report, p.config.run.queue_depth);
  const bool terminal = options.progress_on_terminal && isatty(STDERR_FILENO);
  detail::ProgressLine progress(terminal, p.config.run.log_interval_s, p.source->expectedScans());

  std::exception_ptr failure;
  try {
    reader.start();
    std::size_t last_scans = 0;
    while (auto e = reader.next()) {
      scheduler.push(std::move(*e));
      if (proc.scansProcessed() != last_scans) {
        last_scans = proc.scansProcessed();
        progress.update(last_scans, proc.pointsProcessed(), toSeconds(scheduler.lastStamp() - scheduler.firstStamp()));
      }
      if (options.interrupt && options.interrupt->load()) {
        result.interrupted = true;
        break;
      }
    }
    reader.stop();
    try {
      reader.rethrowIfFailed();
    } catch (...) {
      failure = std::current_exception();  // reported after the readable prefix is processed
    }
    if (!result.interrupted) scheduler.drain();
    proc.finishScans();  // the map thread's last scans; its failure, if any, is the run's
  } catch (...) {
    if (!failure) failure = std::current_exception();
    reader.stop();
  }
  progress.done();
  // Nothing integrated (no scan, or none before a failure or an interrupt): the outputs a
  // previous run left in the folder are worth more than an empty mesh over them.
  const bool integrated = proc.scansProcessed() > 0;
  if (!integrated && !result.interrupted && !failure)
    failure = std::make_exception_ptr(DataError(p.config.file, "no scan reached the map (report.json's counters say why)"));
  if (!integrated) logWarn("nothing was integrated: the meshes, trajectory and map in " + options.out_dir + " were left as they were");
  else if (result.interrupted) logWarn("interrupted: writing what has been built so far");

  // Whatever happened, finish the stages and export what exists.
  try {
    if (integrated) proc.flush();
    finishStages(p, report);
    if (integrated) exportOutputs(p, proc, options.out_dir, report);
  } catch (...) {
    if (!failure) failure = std::current_exception();
  }
  // The map last, on its own: a failed export or a full budget must not cost the map.
  if (!options.save_map.empty() && proc.map() && integrated) {
    try {
      MapFileInfo info = map_info;
      info.scans += proc.scansProcessed();
      saveMap(*proc.map(), info, options.save_map);
      report.set("map_saved", {{"file", options.save_map}, {"blocks", proc.map()->blockCount()}, {"scans", info.scans}});
      logInfo("saved the map to " + options.save_map + " (" + std::to_string(proc.map()->blockCount()) + " blocks)");
    } catch (...) {
      if (!failure) failure = std::current_exception();
    }
  }

  result.scans_processed = proc.scansProcessed();
  reportDroppedScans(report, p.config.run, scheduler.maxLatenessOfDroppedScans(), result.scans_processed);
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  result.recording_seconds = scheduler.started() ? toSeconds(scheduler.lastStamp() - scheduler.firstStamp()) : 0.0;
  report.set("pipeline", p.config.name);
  report.set("pipeline_file", p.config.file);
  report.set("stages", p.description);
  report.set("scans", result.scans_processed);
  report.set("points", proc.pointsProcessed());
  report.set("wall_seconds", result.wall_seconds);
  report.set("recording_seconds", result.recording_seconds);
  report.set("real_time_factor", result.wall_seconds > 0 ? result.recording_seconds / result.wall_seconds : 0.0);
  report.set("peak_rss_bytes", peakRssBytes());
  report.set("page_faults", minorPageFaults());
  report.set("malloc", mallocSettings());  // semesh/util/malloc_tuning.hpp
  {
    // Busy and idle time per thread: the busiest one bounds the wall time.
    const double main_cpu = detail::threadCpuSeconds() - main_cpu_start, process_cpu = detail::processCpuSeconds() - process_cpu_start;
    const double reader_cpu = reader.cpuSeconds(), map_cpu = proc.mapThreadCpuSeconds();
    auto thread = [&](double cpu) { return nlohmann::json{{"cpu_s", cpu}, {"idle_s", std::max(0.0, result.wall_seconds - cpu)}}; };
    report.set("threads", {{"main", thread(main_cpu)},
                           {"reader", thread(reader_cpu)},
                           {"map", thread(map_cpu)},
                           {"workers_cpu_s", std::max(0.0, process_cpu - main_cpu - reader_cpu - map_cpu)},
                           {"process_cpu_s", process_cpu}});
  }
  report.set("memory_over_time", proc.memoryOverTime());  // the last entry (recording_s -1) is the end of the run
  report.set("interrupted", result.interrupted);
  report.set("failed", static_cast<bool>(failure));
  // The outputs hold only part of the recording: interrupted, or failed after scans were in.
  report.set("partial", integrated && (result.interrupted || static_cast<bool>(failure)));
  if (const SemanticMap* m = proc.map())
    report.set("map", {{"blocks", m->blockCount()}, {"voxels", m->voxelCount()}, {"voxel_size", m->voxelSize()},
                       {"bytes", m->blockCount() * m->bytesPerBlock()}});
  if (p.mesher)
    report.set("mesh", {{"vertices", p.mesher->mesh().vertices.size()}, {"faces", p.mesher->mesh().faces.size()}});
  try {
    std::ostringstream text;
    text << std::setw(2) << report.toJson() << '\n';
    writeFileAtomically((fs::path(options.out_dir) / "report.json").string(), text.str());
  } catch (const std::exception& e) {
    logWarn(std::string("report.json: ") + e.what());
  }
  for (auto& o : p.observers) {
    try {
      o->runEnded(options.interrupt);
    } catch (const std::exception& e) {
      logWarn(std::string("observer: ") + e.what());
    }
  }
  if (failure) std::rethrow_exception(failure);
}

}  // namespace semesh
