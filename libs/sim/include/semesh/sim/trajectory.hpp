#pragma once
// A smooth handheld / walking trajectory of the IMU frame: a uniform cubic B-spline
// through the position control points (C2), heading along the velocity plus optional head
// turns, and a small walking bob. Velocity, acceleration and body angular rate are exact
// derivatives, so the simulated IMU is analytic, not differentiated from samples.
#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "semesh/sim/scene.hpp"

namespace semesh::sim {

struct TrajectoryOptions {
  double duration_s = 20.0;
  double speed = 1.0;             ///< mean walking speed, m/s (0.5-1.5)
  double height = 1.5;            ///< above the floor, m
  double bob_amplitude = 0.02;    ///< vertical bob, m
  double bob_frequency = 1.8;     ///< steps per second
  double sway_deg = 8.0;          ///< head-turn amplitude added to the heading, degrees
  double sway_frequency = 0.25;   ///< head turns per second
  std::uint64_t seed = 1;
};

struct TrajectoryState {
  Eigen::Isometry3d T_W_I = Eigen::Isometry3d::Identity();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      ///< world frame
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  ///< world frame
  Eigen::Vector3d omega_body = Eigen::Vector3d::Zero();    ///< angular rate in frame I
};

class Trajectory {
 public:
  Trajectory(const Scene& scene, const TrajectoryOptions& options);
  /// State at t seconds after the start (0 <= t <= duration).
  TrajectoryState at(double t) const;
  double duration() const { return options_.duration_s; }
  /// Largest yaw rate over the trajectory (sampled), rad/s.
  double maxYawRate() const;

 private:
  void positionDerivs(double t, Eigen::Vector3d& p, Eigen::Vector3d& v, Eigen::Vector3d& a) const;

  TrajectoryOptions options_;
  std::vector<Eigen::Vector3d> control_;  ///< B-spline control points (z handled separately)
  double knot_dt_ = 1.0;
};

}  // namespace semesh::sim
