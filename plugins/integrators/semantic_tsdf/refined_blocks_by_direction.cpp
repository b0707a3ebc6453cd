#include "refined_blocks_by_direction.hpp"

#include <algorithm>
#include <cmath>

namespace semesh::tsdf {

namespace {

constexpr double kBin = M_PI / 180.0;  // one degree

/// atan2 within 0.004 rad (a quarter of a bin), without libm: a ray's bin is looked up
/// for every point of every scan.
double fastAtan2(double y, double x) {
  const double ax = std::abs(x), ay = std::abs(y);
  if (ax == 0 && ay == 0) return 0;
  const double a = std::min(ax, ay) / std::max(ax, ay);
  double r = a * (M_PI / 4 + 0.273 * (1 - a));
  if (ay > ax) r = M_PI / 2 - r;
  if (x < 0) r = M_PI - r;
  return y < 0 ? -r : r;
}

int wrapAzimuth(int a) { return ((a % 360) + 360) % 360; }

/// The bins a box may cover seen from o: elevation el0..el1, azimuth az0..az1 (modulo 360;
/// az1 - az0 >= 359 when the box lies over or under o).
struct BinRange {
  int az0, az1, el0, el1;
};

BinRange binRange(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& o) {
  // Horizontal distances from o to the footprint: the nearest may lie on an edge, the
  // farthest is a corner. Elevations are extreme at the top and bottom faces.
  const double dx = std::max({lo.x() - o.x(), 0.0, o.x() - hi.x()}), dy = std::max({lo.y() - o.y(), 0.0, o.y() - hi.y()});
  const double near = std::hypot(dx, dy);
  double far = 0;
  double corner_az[4];
  for (int k = 0; k < 4; ++k) {
    const double x = (k & 1 ? hi.x() : lo.x()) - o.x(), y = (k & 2 ? hi.y() : lo.y()) - o.y();
    far = std::max(far, std::hypot(x, y));
    corner_az[k] = std::atan2(y, x);
  }
  const double z_lo = lo.z() - o.z(), z_hi = hi.z() - o.z();
  const double el_max = std::atan2(z_hi, z_hi > 0 ? near : far), el_min = std::atan2(z_lo, z_lo < 0 ? near : far);
  BinRange r{0, 359, 0, 179};
  r.el0 = std::clamp(static_cast<int>(std::floor((el_min + M_PI / 2) / kBin)) - 1, 0, 179);
  r.el1 = std::clamp(static_cast<int>(std::floor((el_max + M_PI / 2) / kBin)) + 1, 0, 179);
  if (near == 0) return r;  // o over or under the footprint: every azimuth
  // Otherwise the footprint's azimuths span less than half a turn: measured from the first
  // corner's, unwrapped.
  double lo_az = 0, hi_az = 0;
  for (double a : corner_az) {
    double d = a - corner_az[0];
    while (d > M_PI) d -= 2 * M_PI;
    while (d <= -M_PI) d += 2 * M_PI;
    lo_az = std::min(lo_az, d);
    hi_az = std::max(hi_az, d);
  }
  r.az0 = static_cast<int>(std::floor((corner_az[0] + lo_az + M_PI) / kBin)) - 1;
  r.az1 = static_cast<int>(std::floor((corner_az[0] + hi_az + M_PI) / kBin)) + 1;
  return r;
}

}  // namespace

std::size_t RefinedBlocksByDirection::binOf(const Eigen::Vector3d& dir) {
  // Both angles are offset to be non-negative, so truncation is the floor.
  const int az = std::min(static_cast<int>((fastAtan2(dir.y(), dir.x()) + M_PI) * (1.0 / kBin)), kAzimuthBins - 1);
  const double horizontal = std::sqrt(dir.x() * dir.x() + dir.y() * dir.y());
  const int el = std::clamp(static_cast<int>((fastAtan2(dir.z(), horizontal) + M_PI / 2) * (1.0 / kBin)), 0, kElevationBins - 1);
  return static_cast<std::size_t>(az + kAzimuthBins * el);
}

void RefinedBlocksByDirection::index(const SemanticMap& map, const std::vector<BlockIndex>& refined, const Eigen::Vector3d& origin) {
  origin_ = origin;
  block_size_ = map.blockSize();
  lattice_offset_ = map.gridOffset();  // where the voxels of block 0 begin
  blocks_ = refined;
  const std::size_t bins = static_cast<std::size_t>(kAzimuthBins * kElevationBins);
  std::vector<BinRange> ranges;
  ranges.reserve(blocks_.size());
  bin_start_.assign(bins + 1, 0);
  auto forEachBin = [&](const BinRange& r, auto&& fn) {
    const int az_end = std::min(r.az1, r.az0 + kAzimuthBins - 1);
    for (int el = r.el0; el <= r.el1; ++el)
      for (int a = r.az0; a <= az_end; ++a) fn(static_cast<std::size_t>(wrapAzimuth(a) + kAzimuthBins * el));
  };
  centre_.clear();
  centre_.reserve(blocks_.size());
  for (const BlockIndex& b : blocks_) {
    const Eigen::Vector3d lo = b.cast<double>() * block_size_ + Eigen::Vector3d::Constant(lattice_offset_);
    centre_.push_back(lo + Eigen::Vector3d::Constant(0.5 * block_size_) - origin);
    ranges.push_back(binRange(lo, lo + Eigen::Vector3d::Constant(block_size_), origin));
    forEachBin(ranges.back(), [&](std::size_t k) { ++bin_start_[k + 1]; });
  }
  for (std::size_t k = 0; k < bins; ++k) bin_start_[k + 1] += bin_start_[k];
  entries_.resize(bin_start_[bins]);
  // Each bin nearest first, so that a ray stops at the first block beyond its end: the
  // blocks are entered in that order.
  near_.resize(blocks_.size());
  const double radius = std::sqrt(0.75) * block_size_;
  for (std::size_t i = 0; i < blocks_.size(); ++i) near_[i] = centre_[i].norm() - radius;
  std::vector<std::uint32_t> order(blocks_.size());
  for (std::uint32_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return near_[a] != near_[b] ? near_[a] < near_[b] : a < b; });
  std::vector<std::uint32_t> fill(bin_start_.begin(), bin_start_.end() - 1);
  for (const std::uint32_t i : order) forEachBin(ranges[i], [&](std::size_t k) { entries_[fill[k]++] = i; });
}

}  // namespace semesh::tsdf
