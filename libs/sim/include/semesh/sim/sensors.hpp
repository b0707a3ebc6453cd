#pragma once
// Simulated sensors: a spinning LiDAR whose every column fires at its own time from the
// pose at that time, a MEMS-like IMU, and pinhole + radtan cameras with ground-truth and
// model-like panoptic masks.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "semesh/sim/raycaster.hpp"
#include "semesh/calibration.hpp"
#include "semesh/class_table.hpp"
#include "semesh/messages.hpp"
#include "semesh/sim/trajectory.hpp"

namespace semesh::sim {

struct LidarOptions {
  int beams = 32;
  int columns = 1024;
  double rate_hz = 10.0;
  double vertical_fov_deg = 45.0;
  double range_noise = 0.01;  ///< metres, 1 sigma
  double dropout = 0.01;      ///< probability that a return is lost
  double min_range = 0.3, max_range = 100.0;
};

/// Per point of the organized scan (row = ring, column-major firing order).
struct LidarTruth {
  std::uint16_t label = kNoLabel;
  std::uint32_t instance = 0;
  float range = 0.0f;  ///< noise-free range, 0 when there is no return
  Eigen::Vector3f world = Eigen::Vector3f::Zero();  ///< the noise-free hit in the world frame
};

struct SimulatedScan {
  Timestamp stamp = 0;  ///< time of column 0
  int beams = 0, columns = 0;
  /// Organized beams x columns, row-major by ring; no return = all zeros.
  std::vector<Eigen::Vector3f> points;   ///< in frame L at the firing time
  std::vector<std::uint32_t> t_ns;       ///< since `stamp`
  std::vector<float> intensity;
  std::vector<LidarTruth> truth;
};

class LidarSim {
 public:
  LidarSim(const LidarOptions& options, const Eigen::Isometry3d& T_I_L);
  /// The scan starting at t0 seconds after the trajectory start; stamps are `epoch` + t.
  SimulatedScan scan(const RayCaster& caster, const Scene& scene, const Trajectory& traj, double t0, Timestamp epoch,
                     std::uint64_t seed, std::uint64_t scan_index) const;
  const LidarOptions& options() const { return options_; }
  double beamElevation(int ring) const;  ///< radians; ring 0 is the top beam (Ouster)
  /// Unit direction in L of (ring, column); column 0 points backwards (-x), spinning
  /// counter-clockwise seen from above.
  Eigen::Vector3f direction(int ring, int column) const;

 private:
  LidarOptions options_;
  Eigen::Isometry3d T_I_L_;
};

struct ImuOptions {
  double rate_hz = 200.0;
  double gyro_noise = 1.7e-4;        ///< rad/s/sqrt(Hz)
  double accel_noise = 2.0e-3;       ///< m/s^2/sqrt(Hz)
  double gyro_bias_walk = 2.0e-5;    ///< rad/s^2/sqrt(Hz)
  double accel_bias_walk = 3.0e-4;   ///< m/s^3/sqrt(Hz)
  double gyro_bias0 = 2.0e-3;        ///< initial bias magnitude per axis, rad/s
  double accel_bias0 = 2.0e-2;       ///< m/s^2
  double gravity = 9.81;
};

/// IMU samples over [0, duration] (specific force and body rate of the trajectory, plus
/// white noise and a bias random walk).
std::vector<ImuSample> simulateImu(const Trajectory& traj, const ImuOptions& o, Timestamp epoch, std::uint64_t seed);

struct CameraOptions {
  int width = 640, height = 480;
  double fx = 380, fy = 380, cx = 320, cy = 240;
  std::vector<double> radtan{-0.12, 0.03, 0.0005, -0.0003};
  double rate_hz = 10.0;
  double phase_s = 0.03;  ///< capture times are phase + k / rate (offset from the LiDAR)
  std::string name = "cam0";
  Eigen::Isometry3d T_C_I = Eigen::Isometry3d::Identity();
};

struct RenderedFrame {
  Timestamp stamp = 0;
  cv::Mat image;     ///< BGR8
  cv::Mat segments;  ///< CV_32S: ground-truth panoptic segment id, 0 = void
  std::vector<PanopticSegment> segments_info;
};

class CameraSim {
 public:
  explicit CameraSim(const CameraOptions& options);
  RenderedFrame render(const RayCaster& caster, const Scene& scene, const ClassTable& classes, const Trajectory& traj,
                       double t, Timestamp epoch) const;
  CameraCalibration calibration() const;
  const CameraOptions& options() const { return options_; }

 private:
  CameraOptions options_;
  std::vector<Eigen::Vector3f> rays_C_;  ///< unit ray per pixel through the distortion model
};

/// A model-like imperfect version of a ground-truth mask: boundaries moved by a few
/// pixels, some wrong classes, small objects missed, scores below 1.
RenderedFrame imperfectMask(const RenderedFrame& truth, const std::vector<std::uint16_t>& scene_classes,
                            std::uint64_t seed, std::uint64_t frame_index);

}  // namespace semesh::sim
