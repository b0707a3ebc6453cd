// Throughput of the reading stages: PointCloud2 decoding (an Ouster 32 x 1024 scan), a
// panoptic mask's PNG (semesh's decoding and OpenCV's), and the simulator's LiDAR scan.
// Run: build/bin/bench_io
#include <cstring>

#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "semesh/util/image_codec.hpp"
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

/// A 752 x 480 COCO-panoptic mask as models write them: a few hundred flat segments (id
/// colours) with straight and curved borders, PNG with libpng's default filters.
std::vector<std::uint8_t> panopticMaskPng() {
  cv::Mat mask(480, 752, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::RNG rng(3);
  for (int s = 0; s < 300; ++s) {
    const cv::Scalar id(rng.uniform(0, 4), rng.uniform(0, 256), rng.uniform(1, 256));
    const cv::Point c(rng.uniform(0, 752), rng.uniform(0, 480));
    if (s % 2) cv::rectangle(mask, c, c + cv::Point(rng.uniform(4, 120), rng.uniform(4, 90)), id, cv::FILLED);
    else cv::circle(mask, c, rng.uniform(3, 60), id, cv::FILLED);
  }
  std::vector<std::uint8_t> png;
  cv::imencode(".png", mask, png);
  return png;
}

void BM_DecodeMaskPng(benchmark::State& state) {
  const std::vector<std::uint8_t> png = panopticMaskPng();
  const bool semesh_decoder = state.range(0) == 0;
  state.SetLabel(semesh_decoder ? "semesh decodeImage" : "OpenCV imdecode (libpng)");
  for (auto _ : state) {
    const cv::Mat m = semesh_decoder ? decodeImage(png.data(), png.size(), ImageChannels::Color, "mask")
                                     : cv::imdecode(png, cv::IMREAD_COLOR);
    benchmark::DoNotOptimize(m.data);
  }
  state.SetBytesProcessed(state.iterations() * 752 * 480 * 3);  // decoded bytes
  state.counters["png_KiB"] = static_cast<double>(png.size()) / 1024.0;
  setMemory(state);
}
BENCHMARK(BM_DecodeMaskPng)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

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
