// The same simulator scans integrated by semesh's semantic_tsdf (semantics on and off)
// and by Open3D's VoxelBlockGrid (CPU, tensor API), in one run, with the ratio. Built
// only when Debian's libopen3d-dev is found at configure time.
//
// Open3D integrates depth images, not LiDAR scans, so each scan is first drawn into four
// pinhole depth images around the sensor (90 degrees of azimuth each, one pixel per
// LiDAR column and roughly one row per beam); that conversion is timed separately, as a
// LiDAR user of Open3D would have to do it.
//
//   build/bin/bench_open3d_tsdf [--beams 64] [--scans 30] [--voxel 0.1] [--trunc 0.3] [--strategy simple] [--check]
// --check (the test): also compares the two TSDFs' surfaces and fails when they disagree.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <open3d/core/Tensor.h>
#include <open3d/t/geometry/Image.h>
#include <open3d/t/geometry/PointCloud.h>
#include <open3d/t/geometry/VoxelBlockGrid.h>

#include "semesh/bench/bench_support.hpp"
#include "semesh/report.hpp"
#include "semesh/voxel_block_map.hpp"

using namespace semesh;
using namespace semesh::cli;
namespace o3c = open3d::core;
namespace o3g = open3d::t::geometry;

namespace {

/// Four virtual pinhole cameras at the LiDAR, looking along azimuth 0, 90, 180, 270 deg.
struct DepthRig {
  int width = 256, height = 72;
  double fx = 128, fy = 80, cx = 127.5, cy = 35.5;
  std::vector<Eigen::Matrix3d> R_L_C;  ///< camera axes (x right, y down, z forward) in L

  explicit DepthRig(int columns, int beams) {
    width = columns / 4;
    fx = width / 2.0;  // 90 degrees across the width
    cx = (width - 1) / 2.0;
    // One row per beam near the centre; the 45 degree vertical field inside the image
    // also at the image's sides, 45 degrees off its axis (where y / z grows by sqrt 2).
    const double beam_step = (45.0 / std::max(1, beams - 1)) * M_PI / 180.0;
    fy = 1.0 / std::tan(beam_step);
    height = static_cast<int>(std::ceil(2 * fy * std::tan(23.0 * M_PI / 180.0) * std::sqrt(2.0))) + 2;
    cy = (height - 1) / 2.0;
    for (int c = 0; c < 4; ++c) {
      const double th = c * M_PI / 2;
      Eigen::Matrix3d R;
      R.col(0) = Eigen::Vector3d(std::sin(th), -std::cos(th), 0);
      R.col(1) = Eigen::Vector3d(0, 0, -1);
      R.col(2) = Eigen::Vector3d(std::cos(th), std::sin(th), 0);
      R_L_C.push_back(R);
    }
  }

  o3c::Tensor intrinsic() const {
    return o3c::Tensor(std::vector<double>{fx, 0, cx, 0, fy, cy, 0, 0, 1}, {3, 3}, o3c::Float64);
  }

  /// Depth images (metres, 0 = none) of one scan; returns how many points fell outside.
  std::size_t draw(const LabelledCloud& points, std::vector<std::vector<float>>& depth) const {
    depth.assign(4, std::vector<float>(static_cast<std::size_t>(width) * height, 0.0f));
    std::size_t outside = 0;
    for (const auto& p : points.points) {
      const double az = std::atan2(p.y, p.x);
      const int c = static_cast<int>(std::lround(az / (M_PI / 2))) & 3;
      const Eigen::Vector3d q = R_L_C[static_cast<std::size_t>(c)].transpose() * Eigen::Vector3d(p.x, p.y, p.z);
      if (q.z() <= 0.05) {
        ++outside;
        continue;
      }
      const int u = static_cast<int>(std::lround(fx * q.x() / q.z() + cx)), v = static_cast<int>(std::lround(fy * q.y() / q.z() + cy));
      if (u < 0 || v < 0 || u >= width || v >= height) {
        ++outside;
        continue;
      }
      float& d = depth[static_cast<std::size_t>(c)][static_cast<std::size_t>(v) * width + u];
      if (d == 0 || q.z() < d) d = static_cast<float>(q.z());
    }
    return outside;
  }
};

o3c::Tensor worldToCamera(const Eigen::Isometry3d& T_W_L, const Eigen::Matrix3d& R_L_C) {
  Eigen::Isometry3d T_L_C = Eigen::Isometry3d::Identity();
  T_L_C.linear() = R_L_C;
  const Eigen::Matrix4d T_C_W = (T_W_L * T_L_C).inverse().matrix();
  std::vector<double> v(16);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) v[static_cast<std::size_t>(r * 4 + c)] = T_C_W(r, c);
  return o3c::Tensor(v, {4, 4}, o3c::Float64);
}

double sum(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  int beams = 64, scans = 30;
  double voxel = 0.1, trunc = 0.3;
  bool check = false;
  std::string strategy = "simple";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    if (a == "--beams") beams = std::stoi(value());
    else if (a == "--scans") scans = std::stoi(value());
    else if (a == "--voxel") voxel = std::stod(value());
    else if (a == "--trunc") trunc = std::stod(value());
    else if (a == "--strategy") strategy = value();
    else if (a == "--check") check = true;
    else {
      std::fprintf(stderr, "usage: bench_open3d_tsdf [--beams N] [--scans N] [--voxel S] [--trunc M] [--strategy simple|merged|fast] [--check]\n");
      return 2;
    }
  }
  const std::vector<BenchScan> data = simulateBenchScans(beams, 1024, scans, 7);
  double points = 0;
  for (const BenchScan& s : data) points += static_cast<double>(s.points.size());
  std::printf("%d scans of %d x 1024 (%.0f points each), voxel %.3f m, truncation %.2f m, 2 cores\n", scans, beams,
              points / scans, voxel, trunc);

  // semesh: semantic_tsdf, semantics on and off, its default strategy.
  const Calibration calibration;
  const ClassTable classes = ClassTable::ade20k();
  std::vector<double> ours_on, ours_off;
  SemanticMap map_off(voxel);
  for (const bool semantics : {true, false}) {
    auto stage = makeBenchStage(StageKind::Integrator, "semantic_tsdf",
                                {"voxel_size=" + std::to_string(voxel), "truncation_voxels=" + std::to_string(trunc / voxel),
                                 std::string("semantics=") + (semantics ? "true" : "false"), "strategy=" + strategy},
                                calibration, classes);
    auto* integrator = dynamic_cast<Integrator*>(stage.get());
    RunReport report;
    integrator->start(report);
    SemanticMap map(voxel);
    for (const BenchScan& s : data) {
      BlockIndexSet changed;
      const auto t0 = std::chrono::steady_clock::now();
      integrator->integrate(s.points, s.T_W_L, map, changed);
      (semantics ? ours_on : ours_off).push_back(secondsSince(t0));
    }
    if (!semantics) map_off = std::move(map);
  }

  // Open3D: the same scans as depth images.
  const DepthRig rig(1024, beams);
  const o3c::Device cpu("CPU:0");
  o3g::VoxelBlockGrid grid({"tsdf", "weight"}, {o3c::Float32, o3c::Float32}, {{1}, {1}}, static_cast<float>(voxel), 8, 40000, cpu);
  const o3c::Tensor K = rig.intrinsic();
  const float multiplier = static_cast<float>(trunc / voxel);
  std::vector<double> convert_s, integrate_s;
  std::size_t outside = 0;
  std::vector<std::vector<float>> depth;
  for (const BenchScan& s : data) {
    auto t0 = std::chrono::steady_clock::now();
    outside += rig.draw(s.points, depth);
    std::vector<o3g::Image> images;
    for (auto& d : depth) images.emplace_back(o3c::Tensor(d, {rig.height, rig.width, 1}, o3c::Float32, cpu));
    convert_s.push_back(secondsSince(t0));
    t0 = std::chrono::steady_clock::now();
    for (int c = 0; c < 4; ++c) {
      const o3c::Tensor T_C_W = worldToCamera(s.T_W_L, rig.R_L_C[static_cast<std::size_t>(c)]);
      const o3c::Tensor blocks = grid.GetUniqueBlockCoordinates(images[static_cast<std::size_t>(c)], K, T_C_W, 1.0f, 80.0f, multiplier);
      grid.Integrate(blocks, images[static_cast<std::size_t>(c)], K, T_C_W, 1.0f, 80.0f, multiplier);
    }
    integrate_s.push_back(secondsSince(t0));
  }
  std::vector<double> o3d_total(convert_s.size());
  for (std::size_t i = 0; i < convert_s.size(); ++i) o3d_total[i] = convert_s[i] + integrate_s[i];

  const TimingStats on = timingStats(ours_on), off = timingStats(ours_off), ci = timingStats(integrate_s), tot = timingStats(o3d_total),
                    cv = timingStats(convert_s);
  std::printf("%-44s %9s %9s %9s\n", "integrator", "median_ms", "p95_ms", "mean_ms");
  std::printf("%-44s %9.2f %9.2f %9.2f\n", ("semesh semantic_tsdf " + strategy + ", semantics on").c_str(), on.median_ms, on.p95_ms,
              on.mean_ms);
  std::printf("%-44s %9.2f %9.2f %9.2f\n", ("semesh semantic_tsdf " + strategy + ", semantics off").c_str(), off.median_ms, off.p95_ms,
              off.mean_ms);
  std::printf("%-44s %9.2f %9.2f %9.2f\n", "Open3D VoxelBlockGrid, from 4 depth images", ci.median_ms, ci.p95_ms, ci.mean_ms);
  std::printf("%-44s %9.2f %9.2f %9.2f\n", "  + drawing the scan into them", tot.median_ms, tot.p95_ms, tot.mean_ms);
  std::printf("(drawing alone %.2f ms median; %.1f points per scan outside the four images)\n", cv.median_ms,
              static_cast<double>(outside) / scans);
  std::printf("ratio Open3D / semesh (sums over scans): %.2fx with drawing, %.2fx without, against semantics on; "
              "%.2fx / %.2fx against semantics off\n",
              sum(o3d_total) / sum(ours_on), sum(integrate_s) / sum(ours_on), sum(o3d_total) / sum(ours_off),
              sum(integrate_s) / sum(ours_off));
  std::printf("Open3D blocks: %lld, semesh blocks (semantics off): %zu\n", static_cast<long long>(grid.GetHashMap().Size()),
              map_off.blockCount());

  if (!check) return 0;
  // The two TSDFs describe the same surface: Open3D's zero crossings lie on semesh's.
  const o3g::PointCloud surface = grid.ExtractPointCloud(1.0f);
  const o3c::Tensor xyz = surface.GetPointPositions().To(o3c::Float64).Contiguous();
  const std::int64_t n = xyz.GetShape(0);
  const double* p = xyz.GetDataPtr<double>();
  // semesh's signed distance at q, trilinear between the eight voxel centres around it
  // (centres at (i + 0.5) voxel); nullopt where one of them is unobserved.
  auto phiAt = [&](const Eigen::Vector3d& q) -> std::optional<double> {
    const Eigen::Vector3d g = q / voxel - Eigen::Vector3d::Constant(0.5);
    const Eigen::Vector3i base = g.array().floor().cast<int>();
    const Eigen::Vector3d f = g - base.cast<double>();
    double phi = 0;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3i o(c & 1, (c >> 1) & 1, c >> 2);
      const SemanticVoxel* v = map_off.voxel(base + o);
      if (!v || !(v->weight > 0)) return std::nullopt;
      const double w = (o.x() ? f.x() : 1 - f.x()) * (o.y() ? f.y() : 1 - f.y()) * (o.z() ? f.z() : 1 - f.z());
      phi += w * v->sdf;
    }
    return phi;
  };
  std::size_t compared = 0, near = 0, half = 0, two = 0;
  for (std::int64_t i = 0; i < n; ++i) {
    const Eigen::Vector3d q(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
    const std::optional<double> phi = phiAt(q);
    if (!phi) continue;
    ++compared;
    const double d = std::abs(*phi);
    half += d <= voxel / 2;
    near += d <= voxel;
    two += d <= 2 * voxel;
  }
  std::printf("|phi| of semesh at Open3D's surface points: <= voxel/2 %.1f %%, <= voxel %.1f %%, <= 2 voxels %.1f %%\n",
              100.0 * half / std::max<std::size_t>(compared, 1), 100.0 * near / std::max<std::size_t>(compared, 1),
              100.0 * two / std::max<std::size_t>(compared, 1));
  // Two TSDF formulations (projective distances from depth images, weight threshold 1,
  // against bands along each LiDAR ray) agree to a voxel or two, not exactly; a wrong frame
  // convention or a half-voxel shift would put most points further off.
  const double share = compared ? static_cast<double>(two) / static_cast<double>(compared) : 0.0;
  std::printf("check: %lld Open3D surface points, %zu inside semesh's observed map, %.1f %% within two voxels of its surface\n",
              static_cast<long long>(n), compared, 100 * share);
  return n > 1000 && compared > static_cast<std::size_t>(n / 2) && share > 0.95 ? 0 : 1;
}
