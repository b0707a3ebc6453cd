#include "scan_processor.hpp"

#include <cmath>

#include "semesh/errors.hpp"
#include "semesh/util/memory.hpp"
#include "thread_clock.hpp"

namespace semesh::detail {

ScanProcessor::ScanProcessor(Pipeline& pipeline, RunReport& report)
    : p_(pipeline), report_(report), feed_uncertainty_(p_.integrator.get(), p_.uncertainty.get()),
      overlap_(pipeline.config.run.overlap_stages), located_(2) {
  for (auto& f : p_.filters) filter_ptrs_.push_back(f.get());
  if (p_.integrator) map_ = std::make_unique<SemanticMap>(p_.config.map.voxel_size);
  // Nobody looks at the mesh before the export when no observer runs: the mesh of the final
  // map is the same whenever it is made (the mesher's contract), so it is made once.
  mesh_on_demand_ = p_.observers.empty();
}

void ScanProcessor::adoptMap(SemanticMap&& map, const std::string& file) {
  if (!p_.integrator) throw DataError(file, "--load-map needs a pipeline with an integrator");
  const double want = p_.config.map.voxel_size;
  if (std::abs(map.voxelSize() - want) > 1e-9 * want)
    throw DataError(file, "holds voxels of " + std::to_string(map.voxelSize()) + " m; the pipeline's map uses " + std::to_string(want) +
                              " m (set map.voxel_size to the map's)");
  map_ = std::make_unique<SemanticMap>(std::move(map));
  p_.integrator->mapLoaded(*map_);
  for (const BlockIndex& b : map_->blockIndices()) carried_.insert(b);
}

nlohmann::json ScanProcessor::memoryOverTime() const {
  nlohmann::json out = memory_over_time_;
  out.push_back({{"recording_s", -1}, {"scans", scans_processed_.load()}, {"rss_mib", currentRssBytes() / 1048576.0},
                 {"peak_rss_mib", peakRssBytes() / 1048576.0}, {"map_blocks", map_ ? map_->blockCount() : 0}});
  return out;
}

ScanProcessor::~ScanProcessor() { joinMapThread(); }

void ScanProcessor::joinMapThread() {
  if (!map_thread_.joinable()) return;
  located_.close();
  map_thread_.join();
}

void ScanProcessor::rethrowMapFailure() {
  if (!map_failed_.load() || !map_failure_) return;
  std::exception_ptr e = map_failure_;
  map_failure_ = nullptr;  // once: the runner then finishes the stages and exports
  std::rethrow_exception(e);
}

void ScanProcessor::finishScans() {
  joinMapThread();
  rethrowMapFailure();
}

void ScanProcessor::mapThread() {
  while (auto s = located_.pop()) {
    if (map_failed_.load()) continue;  // after a failure nothing more goes into the map
    try {
      fuse(**s);
    } catch (...) {
      map_failure_ = std::current_exception();
      map_failed_.store(true);
    }
  }
  map_thread_cpu_s_.store(threadCpuSeconds());
}

void ScanProcessor::process(const LidarScan& scan, const std::vector<LabelledFrame>& frames) {
  rethrowMapFailure();
  if (map_failed_.load()) return;
  OdometryOutput odo;
  odo.lidar_index = scan.lidar_index;
  bool have_pose = false;
  {
    StageTimer t(report_, "odometry", true);
    have_pose = p_.odometry->processScan(scan, odo);
  }
  if (!have_pose || !odo.deskewed) {
    report_.count("odometry.scans_without_pose");
    return;
  }
  if (!odo.T_W_I.matrix().allFinite()) {
    // Whatever the odometry's reason, a non-finite pose must not reach the map or the trajectory.
    report_.count("odometry.scans_with_nonfinite_pose_skipped");
    report_.warnOnce("nonfinite_pose", "the odometry gave non-finite poses; those scans were skipped (see report counters)");
    return;
  }
  trajectory_.push_back(StampedPose{odo.stamp, odo.T_W_I});

  auto located = std::make_unique<LocatedScan>();
  if (p_.transfer) {
    StageTimer t(report_, "transfer", true);
    TransferInput in{odo, frames, *p_.odometry, *p_.calibration, filter_ptrs_};
    p_.transfer->transfer(in, located->labelled);
  } else {
    semesh::toUnlabelled(*odo.deskewed, located->labelled);
  }
  located->odo = odo;
  located->odo.deskewed.reset();  // the odometry's buffer: the map half reads the labelled copy
  located->frames = frames;
  located->points = scan.cloud->size();
  if (!overlap_) {
    fuse(*located);
    return;
  }
  if (!map_thread_.joinable()) map_thread_ = std::thread([this] { mapThread(); });
  located_.push(std::move(located));
}

void ScanProcessor::fuse(const LocatedScan& s) {
  const OdometryOutput& odo = s.odo;
  const LabelledCloud& labelled = s.labelled;
  const std::vector<LabelledFrame>& frames = s.frames;
  BlockIndexSet changed;
  if (!carried_.empty()) changed.swap(carried_);
  const Eigen::Isometry3d T_W_L = odo.T_W_I * p_.calibration->T_I_L;
  if (p_.integrator) {
    StageTimer t(report_, "integrator", true);
    p_.integrator->integrate(labelled, T_W_L, *map_, changed);
  }
  if (p_.uncertainty) {
    StageTimer t(report_, "uncertainty", true);
    feed_uncertainty_(labelled, T_W_L);
    if (feed_uncertainty_.grouped()) report_.count("uncertainty.scans_grouped_by_integrator");
    p_.uncertainty->update(*map_, changed);  // adds the blocks it rescored, for the mesher
  }
  if (p_.mesher && mesh_on_demand_) {
    unmeshed_.insert(changed.begin(), changed.end());  // meshed once, at the end
  } else if (p_.mesher) {
    StageTimer t(report_, "mesher", true);
    p_.mesher->update(*map_, changed);
  }
  const std::size_t scan_number = scans_processed_.load() + 1;
  scans_processed_.store(scan_number);
  points_processed_ += s.points;
  if (!p_.observers.empty()) {
    StageTimer t(report_, "observers", true);
    ScanUpdate u;
    u.stamp = odo.stamp;
    u.scan_number = scan_number;
    u.T_W_I = odo.T_W_I;
    u.points_L = &labelled;
    u.frames = &frames;
    u.mesher = p_.mesher.get();
    u.changed_blocks = &changed;
    u.stop_requested = stop_;
    for (auto& o : p_.observers) o->onScan(u);
  }
  if (scan_number == kGrowthProbeScans) warnOfMapGrowth(scan_number);
  if (scan_number == 1) first_stamp_ = odo.stamp;
  const double recording_s = toSeconds(odo.stamp - first_stamp_);
  if (recording_s >= next_memory_sample_s_) {
    memory_over_time_.push_back({{"recording_s", recording_s}, {"scans", scan_number}, {"rss_mib", currentRssBytes() / 1048576.0},
                                 {"peak_rss_mib", peakRssBytes() / 1048576.0}, {"map_blocks", map_ ? map_->blockCount() : 0}});
    next_memory_sample_s_ = recording_s + 10.0;
  }
  if (save_every_ && map_ && scan_number % save_every_ == 0) {
    StageTimer t(report_, "map_save", true);
    MapFileInfo info = save_info_;
    info.scans += scan_number;
    saveMap(*map_, info, save_path_);
    report_.count("map.periodic_saves");
  }
}

void ScanProcessor::warnOfMapGrowth(std::size_t scans) {
  // A voxel size far too small for the recording fills the memory in minutes; the first
  // scans' growth, carried to the recording's end, says so in seconds. An overestimate
  // (later scans revisit blocks), so it is a warning, not a refusal.
  const auto expected = p_.source->expectedScans();
  const auto headroom = memoryHeadroom();
  if (!map_ || !expected || !headroom) return;
  if (auto text = mapGrowthWarning(map_->blockCount() * map_->bytesPerBlock(), scans, *expected, *headroom, map_->voxelSize()))
    report_.warnOnce("map_growth", *text);
}

void ScanProcessor::flush() {
  joinMapThread();  // a failure it held was rethrown by finishScans() or process()
  if (!map_) return;
  BlockIndexSet changed;
  if (p_.integrator) {
    StageTimer t(report_, "integrator");
    p_.integrator->flush(*map_, changed);
  }
  if (p_.uncertainty) {
    StageTimer t(report_, "uncertainty");
    p_.uncertainty->flush(*map_, changed);
  }
  if (p_.mesher && mesh_on_demand_) {
    changed.insert(unmeshed_.begin(), unmeshed_.end());
    unmeshed_.clear();
  }
  if (p_.mesher && !changed.empty()) {
    StageTimer t(report_, "mesher");
    p_.mesher->update(*map_, changed);  // meshed now or by its finish(), which meshes all it was told
  }
}

}  // namespace semesh::detail
