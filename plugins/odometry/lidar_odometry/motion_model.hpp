#pragma once
// What lidar_odometry knows about the motion without an IMU: the last registered poses
// (a constant-velocity model that predicts the next scan end and moves each point of a
// sweep to its own time), and how far registrations have landed from those predictions
// (the adaptive correspondence threshold).
#include <algorithm>
#include <cmath>
#include <cstddef>

#include <Eigen/Geometry>

#include "semesh/messages.hpp"
#include "semesh/util/so3.hpp"

namespace semesh::lidar_odometry {

/// A body-frame twist held constant between scans: rotation rate w [rad/s] and velocity
/// v [m/s], both in the sensor frame. Rotation and translation are integrated apart
/// (SO(3) x R^3), which at 10-20 Hz scan rates differs from SE(3) by far less than the
/// registration's noise.
class ConstantVelocity {
 public:
  /// The pose of the last registered scan end; the twist is estimated from consecutive ones.
  void update(Timestamp t, const Eigen::Isometry3d& T_W_L) {
    if (have_pose_ && t > t_) {
      const Eigen::Isometry3d delta = T_.inverse() * T_W_L;
      const double dt = static_cast<double>(t - t_) / kNsPerSecond;
      w_ = logSO3(delta.linear()) / dt;
      v_ = delta.translation() / dt;
      have_twist_ = true;
    }
    T_ = T_W_L;
    t_ = t;
    have_pose_ = true;
  }

  /// The sensor pose at t by the model: the last pose moved by the twist (no twist yet:
  /// the last pose itself).
  Eigen::Isometry3d at(Timestamp t) const {
    const double dt = static_cast<double>(t - t_) / kNsPerSecond;
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    if (have_twist_) {
      step.linear() = expSO3(w_ * dt);
      step.translation() = v_ * dt;
    }
    return T_ * step;
  }

  bool hasPose() const { return have_pose_; }
  Timestamp lastStamp() const { return t_; }
  const Eigen::Isometry3d& lastPose() const { return T_; }

 private:
  Eigen::Isometry3d T_ = Eigen::Isometry3d::Identity();
  Timestamp t_ = 0;
  Eigen::Vector3d w_ = Eigen::Vector3d::Zero(), v_ = Eigen::Vector3d::Zero();
  bool have_pose_ = false, have_twist_ = false;
};

/// The correspondence gate from the prediction's own error: after each registration the
/// distance between predicted and registered pose, as the farthest point seen would move
/// (chord of the rotation at that range + translation), is one sample; the gate is three standard
/// deviations of the samples (taken about zero). Until a sample exists (the first scans,
/// or a still sensor) it is `initial`. A sample counts only when the sensor moved at least
/// `min_motion` between the scans: standing still says nothing about how wrong a moving
/// prediction can be.
class AdaptiveThreshold {
 public:
  AdaptiveThreshold(double initial, double min_motion, double floor) : initial_(initial), min_motion_(min_motion), floor_(floor) {}

  void addSample(const Eigen::Isometry3d& predicted, const Eigen::Isometry3d& registered, double moved, double range) {
    if (moved < min_motion_) return;
    const Eigen::Isometry3d error = predicted.inverse() * registered;
    const double angle = Eigen::AngleAxisd(error.linear()).angle();
    const double deviation = 2.0 * range * std::sin(0.5 * angle) + error.translation().norm();
    sum_sq_ += deviation * deviation;
    ++samples_;
  }

  double value() const {
    if (samples_ == 0) return initial_;
    return std::max(floor_, 3.0 * std::sqrt(sum_sq_ / static_cast<double>(samples_)));
  }
  std::size_t samples() const { return samples_; }

 private:
  double initial_, min_motion_, floor_;
  double sum_sq_ = 0;
  std::size_t samples_ = 0;
};

}  // namespace semesh::lidar_odometry
