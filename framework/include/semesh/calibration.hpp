#pragma once
// Sensor calibration: camera intrinsics and extrinsics (Kalibr camchain format) and the
// LiDAR-IMU extrinsic. Transforms follow T_A_B: p_A = T_A_B * p_B.
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "semesh/export.hpp"

namespace semesh {

enum class DistortionModel { None, RadTan, Equidistant };

const char* toString(DistortionModel m);

struct CameraIntrinsics {
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  DistortionModel model = DistortionModel::None;
  /// RadTan: k1 k2 p1 p2 [k3] (OpenCV order); Equidistant: k1 k2 k3 k4.
  std::vector<double> coeffs;
};

struct CameraCalibration {
  std::string name;   ///< "cam0", ...
  std::string topic;  ///< image topic, from Kalibr's rostopic (may be empty)
  CameraIntrinsics intrinsics;
  Eigen::Isometry3d T_C_I = Eigen::Isometry3d::Identity();  ///< IMU -> camera
  /// Kalibr's timeshift_cam_imu: t_imu = t_cam + time_shift_s.
  double time_shift_s = 0.0;
};

struct Calibration {
  std::vector<CameraCalibration> cameras;
  Eigen::Isometry3d T_I_L = Eigen::Isometry3d::Identity();  ///< LiDAR -> IMU
  bool has_lidar_imu = false;
  std::string camchain_file;
  std::string lidar_imu_file;

  /// T_C_L = T_C_I * T_I_L for camera `i`.
  Eigen::Isometry3d T_C_L(std::size_t camera) const { return cameras.at(camera).T_C_I * T_I_L; }
  int findCamera(const std::string& name) const;
  /// The camera for an image topic listed at `position` of a source's camera topics: the
  /// one whose rostopic is the topic (or the topic without /compressed), else `position`
  /// (which may be past the last camera: no calibration).
  std::size_t cameraForTopic(const std::string& topic, std::size_t position) const;
};

/// Tolerance for |R^T R - I| (max abs element) when a rotation is read from a file.
constexpr double kRotationTolerance = 1e-6;

/// Reads a Kalibr camchain YAML (cam0, cam1, ... with T_cam_imu, intrinsics,
/// distortion_model, distortion_coeffs, resolution, timeshift_cam_imu, rostopic).
/// Throws ConfigError naming the file, the key and its line on any problem.
SEMESH_API std::vector<CameraCalibration> loadKalibrCamchain(const std::string& path);

/// Reads a LiDAR-IMU extrinsic file holding a 4x4 `T_imu_lidar` (nested rows or 16 numbers).
SEMESH_API Eigen::Isometry3d loadLidarImuExtrinsic(const std::string& path);

/// Loads both (either path may be empty: no cameras / identity extrinsic).
SEMESH_API Calibration loadCalibration(const std::string& camchain_path,
                                       const std::string& lidar_imu_path);

}  // namespace semesh
