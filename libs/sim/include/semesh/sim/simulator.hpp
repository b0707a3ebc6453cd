#pragma once
// `semesh sim`: a recording with exact ground truth, written in the same formats users
// bring (ROS1 bag, COCO panoptic masks, Kalibr calibration), so the readers under test are
// the ones users run.
#include <cstdint>
#include <string>

#include "semesh/sim/sensors.hpp"

namespace semesh::sim {

struct SimOptions {
  std::string out_dir = "sim_out";
  std::string scene = "hall";
  std::uint64_t seed = 1;
  double duration_s = 20.0;
  LidarOptions lidar;
  ImuOptions imu;
  TrajectoryOptions trajectory;
  int cameras = 1;
  CameraOptions camera;             ///< template for cam0; others turn by 90 degrees each
  std::string image_format = "jpeg";  ///< jpeg (CompressedImage) or raw (Image rgb8)
  /// Also write every camera image as a file, images/<camera>/<stamp_ns>.{jpg,png}, with
  /// the bytes the bag holds: training data for a segmentation model (tools/segmodel).
  bool write_images = false;
  double gt_points_per_m2 = 400.0;
  /// gt_observed.ply keeps one noise-free LiDAR hit per cell of this edge (metres).
  double observed_cell = 0.05;
  Timestamp epoch = 1700000000LL * kNsPerSecond;  ///< time of the trajectory start
};

struct SimSummary {
  std::size_t scans = 0, imu_samples = 0, frames = 0, lidar_points = 0, gt_points = 0, observed_points = 0, triangles = 0;
  double seconds = 0.0;
  std::string scene_description;
};

/// The scene, the trajectory through it and a ray caster, as a run with these options
/// makes them (tests recompute what the simulator wrote from this).
struct SimWorld {
  explicit SimWorld(const SimOptions& o);
  Scene scene;
  Trajectory trajectory;
  RayCaster caster;
};

/// Writes the whole recording into options.out_dir (created if needed).
SimSummary runSimulation(const SimOptions& options);

/// Topic names the simulator writes.
constexpr const char* kLidarTopic = "/os_cloud_node/points";
constexpr const char* kImuTopic = "/imu/data";

/// T_I_L and cam i's T_C_I as the simulator mounts them.
Eigen::Isometry3d simLidarExtrinsic();
Eigen::Isometry3d simCameraExtrinsic(int camera_index);

}  // namespace semesh::sim
