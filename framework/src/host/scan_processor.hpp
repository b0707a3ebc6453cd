#pragma once
// Runs the per-scan stage chain: odometry, label transfer, integration, uncertainty,
// meshing, observers. Owns the map and the trajectory.
//
// Two halves, which overlap with `run.overlap_stages`: the caller's thread locates and
// labels a scan (odometry, transfer; neither reads the map), a map thread fuses it
// (integration, uncertainty, meshing, observers, periodic saves), so scan k+1 is located
// while scan k is fused. The map thread takes scans in the order they were located and
// nothing else writes the map, so the map and the mesh are those of the serial run.
#include <atomic>
#include <deque>
#include <exception>
#include <memory>
#include <thread>
#include <vector>

#include "semesh/util/bounded_queue.hpp"

#include "semesh/host/uncertainty_feed.hpp"
#include "semesh/host/map_io.hpp"
#include "semesh/host/pipeline.hpp"

namespace semesh::detail {

class ScanProcessor {
 public:
  ScanProcessor(Pipeline& pipeline, RunReport& report);
  ~ScanProcessor();  ///< waits for the map thread
  /// Processes one scan with the camera frames near it: locates and labels it here, fuses
  /// it here too or hands it to the map thread. Rethrows (once) a failure of the map
  /// thread, after which it fuses nothing more.
  void process(const LidarScan& scan, const std::vector<LabelledFrame>& frames);
  /// Waits until every scan handed over is fused; rethrows (once) the map thread's failure.
  void finishScans();
  /// After the last scan (also after an interruption), before the stages finish: the
  /// integrator settles what it settles once (instance fragments), the uncertainty stage
  /// scores what still waits, and the mesher is told which blocks changed, so that the
  /// exported mesh carries the final instances and scores.
  void flush();
  /// Continues from a loaded map: checks its voxel size against the integrator's, lets
  /// the integrator index it, and has the first scan treat every block as changed (so
  /// the mesher and the uncertainty see all of it).
  void adoptMap(SemanticMap&& map, const std::string& file);
  /// Saves the map every `every` scans (atomically: the last good file survives a crash).
  void saveEvery(std::size_t every, const std::string& path, const MapFileInfo& info) {
    save_every_ = every;
    save_path_ = path;
    save_info_ = info;
  }
  /// The run's stop request, passed on to observers.
  void setStopRequest(const std::atomic<bool>* stop) { stop_ = stop; }

  /// Scans fused into the map so far (read from any thread).
  std::size_t scansProcessed() const { return scans_processed_.load(); }
  /// CPU seconds of the map thread (0 without one; final once finishScans() returned).
  double mapThreadCpuSeconds() const { return map_thread_cpu_s_.load(); }
  std::size_t pointsProcessed() const { return points_processed_.load(); }
  const std::vector<StampedPose>& trajectory() const { return trajectory_; }
  const SemanticMap* map() const { return map_.get(); }
  /// Resident memory and map size every 10 s of recording time (and at the end):
  /// [{recording_s, scans, rss_mib, peak_rss_mib, map_blocks}].
  nlohmann::json memoryOverTime() const;

 private:
  /// A located and labelled scan, waiting to be fused.
  struct LocatedScan {
    OdometryOutput odo;
    LabelledCloud labelled;
    std::vector<LabelledFrame> frames;
    std::size_t points = 0;
  };
  void fuse(const LocatedScan& s);
  void mapThread();
  void joinMapThread();
  void rethrowMapFailure();

  /// Warns when the map's growth over the first scans, carried to the end, would not fit.
  void warnOfMapGrowth(std::size_t scans);
  static constexpr std::size_t kGrowthProbeScans = 10;

  Pipeline& p_;
  RunReport& report_;
  std::unique_ptr<SemanticMap> map_;
  std::vector<StampedPose> trajectory_;
  std::vector<ProjectionFilter*> filter_ptrs_;
  UncertaintyFeed feed_uncertainty_;  ///< the integrator's grouped points, when both sides can
  std::atomic<std::size_t> scans_processed_{0}, points_processed_{0};
  std::atomic<double> map_thread_cpu_s_{0};
  const std::atomic<bool>* stop_ = nullptr;
  const bool overlap_;
  BoundedQueue<std::unique_ptr<LocatedScan>> located_;  ///< to the map thread
  std::thread map_thread_;
  std::atomic<bool> map_failed_{false};
  std::exception_ptr map_failure_;  ///< set by the map thread before map_failed_
  BlockIndexSet carried_;  ///< loaded blocks the first scan reports as changed
  bool mesh_on_demand_ = false;  ///< no observer: blocks are meshed once, in flush()
  BlockIndexSet unmeshed_;       ///< blocks changed since the mesher last saw them
  Timestamp first_stamp_ = 0;
  double next_memory_sample_s_ = 0;  ///< recording time of the next memory sample
  nlohmann::json memory_over_time_ = nlohmann::json::array();
  std::size_t save_every_ = 0;
  std::string save_path_;
  MapFileInfo save_info_;
};

}  // namespace semesh::detail
