// Throughput of the reading stages: PointCloud2 decoding (an Ouster 32 x 1024 scan), deskew
// against a trajectory, and the simulator's LiDAR scan. Run: build/bin/bench_io
#include <cstring>

#include <benchmark/benchmark.h>

#include "semesh/util/point_fields.hpp"
#include "semesh/report.hpp"
#include "semesh/util/trajectory.hpp"
#include "semesh/sim/simulator.hpp"

using namespace semesh;

namespace {

struct OusterCloud {
  std::vector<std::uint8_t> data;
  PointCloud2View view;
  explicit OusterCloud(int beams, int columns) {
    const std::uint32_t step = 48;
    data.assign(static_cast<std::size_t>(beams) * columns * step, 0);
    for (int i = 0; i < beams * columns; ++i) {
      std::uint8_t* p = data.data() + static_cast<std::size_t>(i) * step;
      const float xyz[3] = {5.0f + 0.001f * (i % 97), 1.0f, 0.5f};
      std::memcpy(p, xyz, 12);
      const std::uint32_t t = static_cast<std::uint32_t>((i % columns) * 97656);
      std::memcpy(p + 20, &t, 4);
      p[26] = static_cast<std::uint8_t>(i / columns);
    }
    view.topic = "/bench";
    view.width = static_cast<std::uint32_t>(columns);
    view.height = static_cast<std::uint32_t>(beams);
    view.point_step = step;
    view.row_step = step * view.width;
    view.fields = {{"x", 0, FLOAT32, 1}, {"y", 4, FLOAT32, 1}, {"z", 8, FLOAT32, 1}, {"intensity", 16, FLOAT32, 1},
                   {"t", 20, UINT32, 1}, {"ring", 26, UINT8, 1}};
    view.data = data.data();
    view.size = data.size();
  }
};

void setMemory(benchmark::State& state) { state.counters["peak_rss_MiB"] = static_cast<double>(peakRssBytes()) / (1024.0 * 1024.0); }

void BM_DecodeOusterPointCloud2(benchmark::State& state) {
  const OusterCloud cloud(static_cast<int>(state.range(0)), 1024);
  DecodeStats stats;
  for (auto _ : state) {
    LidarScan s = decodePointCloud2(cloud.view, DecodeOptions{}, stats);
    benchmark::DoNotOptimize(s.cloud->points.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0) * 1024);
  setMemory(state);
}
BENCHMARK(BM_DecodeOusterPointCloud2)->Arg(32)->Arg(64)->Unit(benchmark::kMillisecond);

void BM_SimulateLidarScan(benchmark::State& state) {
  const sim::Scene scene = sim::buildScene(sim::SceneOptions{"hall", 1});
  sim::TrajectoryOptions to;
  to.duration_s = 10;
  const sim::Trajectory traj(scene, to);
  const sim::RayCaster caster(scene);
  sim::LidarOptions lo;
  lo.beams = static_cast<int>(state.range(0));
  const sim::LidarSim lidar(lo, sim::simLidarExtrinsic());
  std::uint64_t k = 0;
  for (auto _ : state) {
    const auto s = lidar.scan(caster, scene, traj, 0.1 * static_cast<double>(k % 90), 0, 1, k);
    benchmark::DoNotOptimize(s.points.data());
    ++k;
  }
  state.SetItemsProcessed(state.iterations() * state.range(0) * 1024);
  setMemory(state);
}
BENCHMARK(BM_SimulateLidarScan)->Arg(32)->Arg(64)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
