#include "semesh/sim/trajectory.hpp"

#include <cmath>
#include <random>

namespace semesh::sim {

Trajectory::Trajectory(const Scene& scene, const TrajectoryOptions& o) : options_(o) {
  std::mt19937_64 rng(o.seed * 104729 + 7);
  std::uniform_real_distribution<double> jitter(-0.25, 0.25), spacing(0.75, 1.25);
  // Laps around the walking area: down one side, U-turn, back the other side.
  const Eigen::Vector2d lo = scene.walk_min, hi = scene.walk_max;
  const double yc = 0.5 * (lo.y() + hi.y()), ry = 0.5 * (hi.y() - lo.y());
  const double straight = hi.x() - lo.x() - 2 * ry;
  const double lap = 2 * straight + 2 * M_PI * ry;
  // Control points about `speed * knot_dt` apart along the lap, with jitter in spacing and
  // position: the spline's speed varies around the mean (0.75x .. 1.25x).
  knot_dt_ = 0.8;
  const double total = o.duration_s * o.speed + 4 * o.speed * knot_dt_;
  auto lapPoint = [&](double u) -> Eigen::Vector2d {
    u = std::fmod(u, lap);
    if (u < straight) return {lo.x() + ry + u, yc - ry};
    u -= straight;
    if (u < M_PI * ry) {
      const double a = -M_PI / 2 + u / ry;
      return {hi.x() - ry + ry * std::cos(a), yc + ry * std::sin(a)};
    }
    u -= M_PI * ry;
    if (u < straight) return {hi.x() - ry - u, yc + ry};
    u -= straight;
    const double a = M_PI / 2 + u / ry;
    return {lo.x() + ry + ry * std::cos(a), yc + ry * std::sin(a)};
  };
  // Start slightly before u = 0 so that t = 0 is well inside the spline's support.
  double s = -2 * o.speed * knot_dt_;
  while (s < total + 4 * o.speed * knot_dt_) {
    Eigen::Vector2d p = lapPoint(s + lap * 10);
    p += Eigen::Vector2d(jitter(rng), jitter(rng)) * std::min(0.6, ry) * 0.5;
    control_.emplace_back(p.x(), p.y(), 0.0);
    s += o.speed * knot_dt_ * spacing(rng);
  }
}

void Trajectory::positionDerivs(double t, Eigen::Vector3d& p, Eigen::Vector3d& v, Eigen::Vector3d& a) const {
  // Uniform cubic B-spline; segment i uses control points i..i+3. Time 0 maps to the
  // start of segment 1 (the first control point lies before the path's start).
  const double u_all = t / knot_dt_ + 1.0;
  int i = static_cast<int>(std::floor(u_all));
  i = std::max(0, std::min(i, static_cast<int>(control_.size()) - 4));
  const double u = u_all - i;
  const double u2 = u * u, u3 = u2 * u;
  const double b[4] = {(1 - u) * (1 - u) * (1 - u) / 6, (3 * u3 - 6 * u2 + 4) / 6, (-3 * u3 + 3 * u2 + 3 * u + 1) / 6, u3 / 6};
  const double db[4] = {-(1 - u) * (1 - u) / 2, (9 * u2 - 12 * u) / 6, (-9 * u2 + 6 * u + 3) / 6, u2 / 2};
  const double ddb[4] = {1 - u, (18 * u - 12) / 6, (-18 * u + 6) / 6, u};
  p.setZero();
  v.setZero();
  a.setZero();
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d& c = control_[static_cast<std::size_t>(i + k)];
    p += b[k] * c;
    v += db[k] * c / knot_dt_;
    a += ddb[k] * c / (knot_dt_ * knot_dt_);
  }
}

TrajectoryState Trajectory::at(double t) const {
  Eigen::Vector3d p, v, a;
  positionDerivs(t, p, v, a);
  const double wb = 2 * M_PI * options_.bob_frequency;
  p.z() = options_.height + options_.bob_amplitude * std::sin(wb * t);
  v.z() = options_.bob_amplitude * wb * std::cos(wb * t);
  a.z() = -options_.bob_amplitude * wb * wb * std::sin(wb * t);
  // Heading along the horizontal velocity, plus head turns; gentle pitch and roll from gait.
  const double vh2 = v.x() * v.x() + v.y() * v.y();
  const double heading = std::atan2(v.y(), v.x());
  const double heading_rate = vh2 > 1e-9 ? (v.x() * a.y() - v.y() * a.x()) / vh2 : 0.0;
  const double ws = 2 * M_PI * options_.sway_frequency, A = options_.sway_deg * M_PI / 180.0;
  const double yaw = heading + A * std::sin(ws * t), yaw_rate = heading_rate + A * ws * std::cos(ws * t);
  const double pitch = 0.03 * std::sin(wb * t + 0.5), pitch_rate = 0.03 * wb * std::cos(wb * t + 0.5);
  const double roll = 0.02 * std::sin(0.5 * wb * t), roll_rate = 0.02 * 0.5 * wb * std::cos(0.5 * wb * t);
  TrajectoryState s;
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX())).toRotationMatrix();
  s.T_W_I.linear() = R;
  s.T_W_I.translation() = p;
  s.velocity = v;
  s.acceleration = a;
  // Z-Y-X Euler rates to body angular velocity.
  const double sr = std::sin(roll), cr = std::cos(roll), sp = std::sin(pitch), cp = std::cos(pitch);
  s.omega_body = Eigen::Vector3d(roll_rate - yaw_rate * sp, pitch_rate * cr + yaw_rate * cp * sr,
                                 -pitch_rate * sr + yaw_rate * cp * cr);
  return s;
}

double Trajectory::maxYawRate() const {
  double m = 0;
  for (double t = 0; t <= options_.duration_s; t += 0.01) {
    const auto s = at(t);
    const Eigen::Vector3d w_world = s.T_W_I.linear() * s.omega_body;
    m = std::max(m, std::abs(w_world.z()));
  }
  return m;
}

}  // namespace semesh::sim
