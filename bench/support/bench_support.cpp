#include "semesh/bench/bench_support.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "semesh/errors.hpp"
#include "semesh/params.hpp"
#include "semesh/host/config.hpp"
#include "semesh/host/plugin_registry.hpp"
#include "semesh/sim/simulator.hpp"

namespace semesh::cli {

std::vector<BenchScan> simulateBenchScans(int beams, int columns, int count, std::uint64_t seed) {
  sim::SimOptions o;
  o.seed = seed;
  o.lidar.beams = beams;
  o.lidar.columns = columns;
  o.duration_s = 1.0 + 0.1 * count + 1.0;
  const sim::SimWorld world(o);
  const sim::LidarSim lidar(o.lidar, sim::simLidarExtrinsic());
  std::vector<BenchScan> out;
  out.reserve(static_cast<std::size_t>(count));
  for (int k = 0; k < count; ++k) {
    const double t0 = 1.0 + 0.1 * k;
    const sim::SimulatedScan s = lidar.scan(world.caster, world.scene, world.trajectory, t0, o.epoch, seed, static_cast<std::uint64_t>(k));
    BenchScan b;
    b.T_W_L = world.trajectory.at(t0).T_W_I * sim::simLidarExtrinsic();
    const Eigen::Isometry3d L0_W = b.T_W_L.inverse();
    b.points.reserve(s.points.size());
    for (std::size_t i = 0; i < s.points.size(); ++i) {
      if (s.truth[i].range <= 0) continue;
      // Exact motion correction: each point from the pose at its own firing time.
      const double t = t0 + s.t_ns[i] * 1e-9;
      const Eigen::Isometry3d T = L0_W * world.trajectory.at(t).T_W_I * sim::simLidarExtrinsic();
      const Eigen::Vector3f p = (T * s.points[i].cast<double>()).cast<float>();
      LabelledPoint q;
      q.x = p.x();
      q.y = p.y();
      q.z = p.z();
      q.intensity = s.intensity[i];
      q.label = s.truth[i].label;
      q.instance = s.truth[i].instance;
      q.confidence = 1.0f;
      q.index = static_cast<std::uint32_t>(i);
      q.views = 1;
      b.points.push_back(q);
    }
    out.push_back(std::move(b));
  }
  return out;
}

std::unique_ptr<Stage> makeBenchStage(StageKind kind, const std::string& plugin, const std::vector<std::string>& overrides,
                                      const Calibration& calibration, const ClassTable& classes) {
  static const PluginRegistry registry(PluginRegistry::defaultSearchPath());
  const SourceLocation where{"bench", 0, 0, ""};
  const PluginInfo& info = registry.require(plugin, kind, where);
  std::map<std::string, ParamSource> given;
  for (const std::string& o : overrides) {
    const auto eq = o.find('=');
    if (eq == std::string::npos) throw ConfigError(where, "'" + o + "' is not key=value");
    given[o.substr(0, eq)] = ParamSource{YAML::Load(o.substr(eq + 1)), SourceLocation{"command line", -1, -1, "--set " + o}, ""};
  }
  // voxel_size=V is the map's (every stage is told it), not a parameter of the stage.
  double voxel_size = 0.1;
  if (const auto it = given.find("voxel_size"); it != given.end()) {
    voxel_size = checkVoxelSize(it->second.value, it->second.where, "voxel_size");
    given.erase(it);
  }
  const ParamSet params = ParamSet::validate(info.schema, given, stageKey(kind), where);
  return info.descriptor->create(StageInit{params, calibration, classes, "", voxel_size});
}

TimingStats timingStats(std::vector<double> s) {
  TimingStats t;
  if (s.empty()) return t;
  std::sort(s.begin(), s.end());
  auto q = [&](double f) { return 1e3 * s[std::min(s.size() - 1, static_cast<std::size_t>(std::floor(f * (s.size() - 1) + 0.5)))]; };
  t.median_ms = q(0.5);
  t.p95_ms = q(0.95);
  t.max_ms = 1e3 * s.back();
  double sum = 0;
  for (double x : s) sum += x;
  t.mean_ms = 1e3 * sum / s.size();
  return t;
}

}  // namespace semesh::cli
