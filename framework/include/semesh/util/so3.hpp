#pragma once
// SO(3) helpers shared by the odometry plugins: hat, exponential and logarithm maps,
// right Jacobian.
#include <cmath>

#include <Eigen/Geometry>

namespace semesh {

inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

inline Eigen::Matrix3d expSO3(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-10) return Eigen::Matrix3d::Identity() + skew(w);
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

inline Eigen::Vector3d logSO3(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

/// Right Jacobian of SO(3) (for d/dw of Exp(w) composed on the right).
inline Eigen::Matrix3d rightJacobian(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-6) return Eigen::Matrix3d::Identity() - 0.5 * skew(w);
  const Eigen::Matrix3d W = skew(w);
  return Eigen::Matrix3d::Identity() - (1 - std::cos(a)) / (a * a) * W + (a - std::sin(a)) / (a * a * a) * W * W;
}

}  // namespace semesh
