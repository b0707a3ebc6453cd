#pragma once
// Runs the per-scan stage chain: odometry, label transfer, integration, uncertainty,
// meshing, observers. Owns the map and the trajectory.
#include <deque>
#include <memory>
#include <vector>

#include "semesh/pipeline.hpp"

namespace semesh::detail {

class ScanProcessor {
 public:
  ScanProcessor(Pipeline& pipeline, RunReport& report);
  /// Processes one scan with the camera frames near it.
  void process(const LidarScan& scan, const std::vector<LabelledFrame>& frames);
  /// The run's stop request, passed on to observers.
  void setStopRequest(const std::atomic<bool>* stop) { stop_ = stop; }

  std::size_t scansProcessed() const { return scans_processed_; }
  std::size_t pointsProcessed() const { return points_processed_; }
  const std::vector<StampedPose>& trajectory() const { return trajectory_; }
  const SemanticMap* map() const { return map_.get(); }

 private:
  Pipeline& p_;
  RunReport& report_;
  std::unique_ptr<SemanticMap> map_;
  std::vector<StampedPose> trajectory_;
  std::vector<ProjectionFilter*> filter_ptrs_;
  std::size_t scans_processed_ = 0;
  const std::atomic<bool>* stop_ = nullptr;
  std::size_t points_processed_ = 0;
};

}  // namespace semesh::detail
