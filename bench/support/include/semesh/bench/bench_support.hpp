#pragma once
// What `semesh bench` subcommands share: simulator scans with exact poses and labels, a
// stage made from a plugin with overrides, and per-scan timing statistics.
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "semesh/calibration.hpp"
#include "semesh/class_table.hpp"
#include "semesh/point_types.hpp"
#include "semesh/stages.hpp"

namespace semesh::cli {

/// One simulated scan, motion-free: points in the LiDAR frame at the scan start, with
/// their ground-truth class, instance and a score of 1.
struct BenchScan {
  LabelledCloud points;
  Eigen::Isometry3d T_W_L = Eigen::Isometry3d::Identity();
};

/// `count` consecutive 10 Hz scans of the simulator's hall walk.
std::vector<BenchScan> simulateBenchScans(int beams, int columns, int count, std::uint64_t seed);

/// A plugin's stage with `overrides` ("key=value", value parsed as YAML) on its defaults;
/// "voxel_size=V" is the map's voxel size the stage is told (default 0.1).
/// The calibration and class table must outlive it.
std::unique_ptr<Stage> makeBenchStage(StageKind kind, const std::string& plugin, const std::vector<std::string>& overrides,
                                      const Calibration& calibration, const ClassTable& classes);

struct TimingStats {
  double median_ms = 0, p95_ms = 0, max_ms = 0, mean_ms = 0;
};
TimingStats timingStats(std::vector<double> seconds);

inline double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace semesh::cli
