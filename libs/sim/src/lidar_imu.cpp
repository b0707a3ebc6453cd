// The spinning LiDAR and the IMU.
#include <cmath>

#include <tbb/parallel_for.h>

#include "rng.hpp"
#include "semesh/sim/sensors.hpp"

namespace semesh::sim {

namespace {
// Random streams, so that each noise source is independent of the others.
enum Stream : std::uint64_t { kRangeNoise = 1, kDropout = 2, kGyro = 3, kAccel = 4, kGyroWalk = 5, kAccelWalk = 6, kBias0 = 7 };

float reflectivity(std::uint16_t label) {
  switch (label) {
    case 0: return 0.6f;   // wall: plaster
    case 3: return 0.35f;  // floor: stone
    case 5: return 0.7f;   // ceiling
    case 8: return 0.15f;  // window
    case 38: return 0.5f;  // railing: metal
    case 42: return 0.55f; // column: marble
    default: return 0.4f;
  }
}
}  // namespace

LidarSim::LidarSim(const LidarOptions& o, const Eigen::Isometry3d& T_I_L) : options_(o), T_I_L_(T_I_L) {}

double LidarSim::beamElevation(int ring) const {
  const double half = 0.5 * options_.vertical_fov_deg * M_PI / 180.0;
  if (options_.beams == 1) return 0.0;
  return half - 2.0 * half * ring / (options_.beams - 1);
}

Eigen::Vector3f LidarSim::direction(int ring, int column) const {
  const double az = 2.0 * M_PI * column / options_.columns;
  const double el = beamElevation(ring);
  return Eigen::Vector3f(static_cast<float>(-std::cos(az) * std::cos(el)), static_cast<float>(-std::sin(az) * std::cos(el)),
                         static_cast<float>(std::sin(el)));
}

SimulatedScan LidarSim::scan(const RayCaster& caster, const Scene& scene, const Trajectory& traj, double t0,
                             Timestamp epoch, std::uint64_t seed, std::uint64_t scan_index) const {
  const LidarOptions& o = options_;
  SimulatedScan s;
  s.beams = o.beams;
  s.columns = o.columns;
  s.stamp = epoch + fromSeconds(t0);
  const std::size_t n = static_cast<std::size_t>(o.beams) * o.columns;
  s.points.assign(n, Eigen::Vector3f::Zero());
  s.t_ns.assign(n, 0);
  s.intensity.assign(n, 0.0f);
  s.truth.assign(n, LidarTruth{});
  const double col_dt = 1.0 / (o.rate_hz * o.columns);
  tbb::parallel_for(0, o.columns, [&](int c) {
    // Every column fires at its own time, from the pose at that time: real motion distortion.
    const double t = t0 + c * col_dt;
    const Eigen::Isometry3d T_W_L = traj.at(t).T_W_I * T_I_L_;
    const Eigen::Vector3f origin = T_W_L.translation().cast<float>();
    const Eigen::Matrix3f R = T_W_L.linear().cast<float>();
    const std::uint32_t dt_ns = static_cast<std::uint32_t>(std::llround(c * col_dt * 1e9));
    for (int r = 0; r < o.beams; ++r) {
      const std::size_t i = static_cast<std::size_t>(r) * o.columns + c;
      s.t_ns[i] = dt_ns;
      const Eigen::Vector3f d_L = direction(r, c);
      const Hit h = caster.cast(origin, R * d_L, static_cast<float>(o.max_range));
      const std::uint64_t key = scan_index * n + i;
      if (!h.hit() || h.distance < o.min_range) continue;
      const float cos_inc = std::abs(h.normal.dot(R * d_L));
      if (cos_inc < 0.05f || uniform01(seed, kDropout, key) < o.dropout) continue;
      const float range = h.distance + static_cast<float>(o.range_noise * gaussian(seed, kRangeNoise, key));
      const std::uint16_t label = scene.tri_class[h.triangle];
      s.points[i] = d_L * range;
      s.intensity[i] = 100.0f * reflectivity(label) * cos_inc / (1.0f + 0.002f * h.distance * h.distance);
      s.truth[i] = LidarTruth{label, scene.tri_instance[h.triangle], h.distance, origin + R * d_L * h.distance};
    }
  });
  return s;
}

std::vector<ImuSample> simulateImu(const Trajectory& traj, const ImuOptions& o, Timestamp epoch, std::uint64_t seed) {
  std::vector<ImuSample> out;
  const double dt = 1.0 / o.rate_hz;
  const std::size_t n = static_cast<std::size_t>(std::floor(traj.duration() * o.rate_hz)) + 1;
  Eigen::Vector3d bg, ba;
  for (int k = 0; k < 3; ++k) {
    bg[k] = o.gyro_bias0 * gaussian(seed, kBias0, static_cast<std::uint64_t>(k));
    ba[k] = o.accel_bias0 * gaussian(seed, kBias0, static_cast<std::uint64_t>(k + 3));
  }
  const Eigen::Vector3d g(0, 0, -o.gravity);
  const double sg = o.gyro_noise / std::sqrt(dt), sa = o.accel_noise / std::sqrt(dt);
  const double wg = o.gyro_bias_walk * std::sqrt(dt), wa = o.accel_bias_walk * std::sqrt(dt);
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = i * dt;
    const TrajectoryState st = traj.at(t);
    ImuSample s;
    s.stamp = epoch + fromSeconds(t);
    const Eigen::Vector3d f = st.T_W_I.linear().transpose() * (st.acceleration - g);
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t key = i * 3 + static_cast<std::uint64_t>(k);
      s.gyro[k] = st.omega_body[k] + bg[k] + sg * gaussian(seed, kGyro, key);
      s.accel[k] = f[k] + ba[k] + sa * gaussian(seed, kAccel, key);
      bg[k] += wg * gaussian(seed, kGyroWalk, key);
      ba[k] += wa * gaussian(seed, kAccelWalk, key);
    }
    out.push_back(s);
  }
  return out;
}

}  // namespace semesh::sim
