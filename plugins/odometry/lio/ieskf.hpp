#pragma once
// The iterated error-state Kalman filter over (R, p, v, b_g, b_a, g) of FAST-LIO2:
// IMU propagation of the nominal state and its covariance, and an iterated update from
// point-to-plane residuals. The error state is [dtheta, dp, dv, dbg, dba, dg] with the
// rotation perturbed on the right: R = R_hat * Exp(dtheta).
#include <Eigen/Dense>

namespace semesh::lio {

struct NavState {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  ///< IMU orientation in the world
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Vector3d bg = Eigen::Vector3d::Zero();
  Eigen::Vector3d ba = Eigen::Vector3d::Zero();
  Eigen::Vector3d g = Eigen::Vector3d(0, 0, -9.81);
};

/// Continuous-time noise densities.
struct ImuNoise {
  double gyro = 0.005;        ///< rad/s/sqrt(Hz)
  double accel = 0.05;        ///< m/s^2/sqrt(Hz)
  double gyro_bias = 1e-4;    ///< rad/s^2/sqrt(Hz)
  double accel_bias = 1e-3;   ///< m/s^3/sqrt(Hz)
};

using Cov18 = Eigen::Matrix<double, 18, 18>;
using Vec18 = Eigen::Matrix<double, 18, 1>;

class Ieskf {
 public:
  NavState x;
  Cov18 P = Cov18::Identity() * 1e-4;

  /// One IMU step of length dt with the measured rate and specific force.
  void propagate(const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel, double dt, const ImuNoise& noise);

  /// x (+) dx on the manifold.
  static NavState boxplus(const NavState& x, const Vec18& dx);
  /// a (-) b in the error-state tangent space.
  static Vec18 boxminus(const NavState& a, const NavState& b);
};

/// Residuals and Jacobians of one linearisation: z_i and the 1x6 rows H_i over
/// [dtheta, dp] (the other error-state blocks do not enter a point-to-plane residual).
struct Linearization {
  Eigen::Matrix<double, 6, 6> HtH = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> Htz = Eigen::Matrix<double, 6, 1>::Zero();
  int count = 0;
};

}  // namespace semesh::lio
