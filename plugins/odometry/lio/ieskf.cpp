#include "ieskf.hpp"

#include "semesh/util/so3.hpp"

namespace semesh::lio {

void Ieskf::propagate(const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel, double dt, const ImuNoise& n) {
  const Eigen::Vector3d w = gyro - x.bg, a = accel - x.ba;
  const Eigen::Matrix3d R = x.R;
  const Eigen::Vector3d acc_w = R * a + x.g;
  // Nominal state.
  x.p += x.v * dt + 0.5 * acc_w * dt * dt;
  x.v += acc_w * dt;
  x.R = R * expSO3(w * dt);
  // Error-state transition.
  Cov18 F = Cov18::Identity();
  F.block<3, 3>(0, 0) = expSO3(-w * dt);
  F.block<3, 3>(0, 9) = -rightJacobian(w * dt) * dt;
  F.block<3, 3>(3, 6) = Eigen::Matrix3d::Identity() * dt;
  F.block<3, 3>(6, 0) = -R * skew(a) * dt;
  F.block<3, 3>(6, 12) = -R * dt;
  F.block<3, 3>(6, 15) = Eigen::Matrix3d::Identity() * dt;
  Cov18 Q = Cov18::Zero();
  Q.block<3, 3>(0, 0).diagonal().setConstant(n.gyro * n.gyro * dt);
  Q.block<3, 3>(6, 6).diagonal().setConstant(n.accel * n.accel * dt);
  Q.block<3, 3>(9, 9).diagonal().setConstant(n.gyro_bias * n.gyro_bias * dt);
  Q.block<3, 3>(12, 12).diagonal().setConstant(n.accel_bias * n.accel_bias * dt);
  P = F * P * F.transpose() + Q;
}

NavState Ieskf::boxplus(const NavState& s, const Vec18& d) {
  NavState o = s;
  o.R = s.R * expSO3(d.segment<3>(0));
  o.p += d.segment<3>(3);
  o.v += d.segment<3>(6);
  o.bg += d.segment<3>(9);
  o.ba += d.segment<3>(12);
  o.g += d.segment<3>(15);
  return o;
}

Vec18 Ieskf::boxminus(const NavState& a, const NavState& b) {
  Vec18 d;
  d.segment<3>(0) = logSO3(b.R.transpose() * a.R);
  d.segment<3>(3) = a.p - b.p;
  d.segment<3>(6) = a.v - b.v;
  d.segment<3>(9) = a.bg - b.bg;
  d.segment<3>(12) = a.ba - b.ba;
  d.segment<3>(15) = a.g - b.g;
  return d;
}

}  // namespace semesh::lio
