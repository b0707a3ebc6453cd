#pragma once
// The per-voxel uncertainty evidence of the paper's section 4 (METHOD.md §5), as pure
// functions of a voxel's histogram, its neighbours' labels, the signed distances around
// it and the points near it, so that each can be checked on hand-made neighbourhoods.
#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Core>

#include "semesh/point_types.hpp"
#include "semesh/voxel_block_map.hpp"

namespace semesh::unc {

/// e_conc = 1 - M_v / S_v over the labelled histogram entries (1 - consensus; 0 when the
/// histogram is empty, where consensus is defined as 1).
inline double labelDispersion(const SemanticVoxel& v) {
  double sum = 0, top = 0;
  for (int k = 0; k < kLabelSlots; ++k) {
    if (v.hist_label[static_cast<std::size_t>(k)] == kNoLabel) continue;
    const double c = v.count(k);
    sum += c;
    top = std::max(top, c);
  }
  return sum > 0 ? 1.0 - top / sum : 0.0;
}

/// e_neigh: 1 when a 6-neighbour carries another label (neighbours without a label do not
/// count; a voxel without a label has none).
inline double neighbourDisagreement(std::uint16_t own, const std::array<std::uint16_t, 6>& neighbours) {
  if (own == kNoLabel) return 0.0;
  for (std::uint16_t n : neighbours)
    if (n != kNoLabel && n != own) return 1.0;
  return 0.0;
}

/// e_grad = clip((|grad phi| - 1) / tau_grad, 0, 1).
inline double gradientExcess(double gradient_norm, double tau_grad) { return std::clamp((gradient_norm - 1.0) / tau_grad, 0.0, 1.0); }

/// Sufficient statistics of the points that fell in a voxel, relative to its centre.
struct PointStats {
  float n = 0;
  Eigen::Vector3f sum = Eigen::Vector3f::Zero();
  std::array<float, 6> outer{};  ///< xx xy xz yy yz zz
  void add(const Eigen::Vector3f& q) {
    n += 1;
    sum += q;
    outer[0] += q.x() * q.x();
    outer[1] += q.x() * q.y();
    outer[2] += q.x() * q.z();
    outer[3] += q.y() * q.y();
    outer[4] += q.y() * q.z();
    outer[5] += q.z() * q.z();
  }
  /// Halves everything (a forgetting step that keeps the covariance's shape).
  void halve() {
    n *= 0.5f;
    sum *= 0.5f;
    for (float& o : outer) o *= 0.5f;
  }
};

/// Accumulates `s` (relative to a centre c_u) into sums relative to c_v = c_u - offset.
inline void accumulateShifted(const PointStats& s, const Eigen::Vector3d& offset, double& n, Eigen::Vector3d& sum, Eigen::Matrix3d& outer) {
  const Eigen::Vector3d sq = s.sum.cast<double>();
  Eigen::Matrix3d S;
  S << s.outer[0], s.outer[1], s.outer[2], s.outer[1], s.outer[3], s.outer[4], s.outer[2], s.outer[4], s.outer[5];
  n += s.n;
  sum += sq + s.n * offset;
  outer += S + sq * offset.transpose() + offset * sq.transpose() + s.n * offset * offset.transpose();
}

/// The point sums of a voxel and its 6-neighbours relative to the voxel's centre, added a
/// voxel at a time: accumulateShifted for offsets along one axis, without the 3x3
/// products (only the axis's row and column of the outer products change).
struct NeighbourhoodSums {
  double n = 0;
  std::array<double, 3> sum{};
  std::array<double, 6> outer{};  ///< xx xy xz yy yz zz

  void add(const PointStats& s) {
    n += s.n;
    for (int k = 0; k < 3; ++k) sum[static_cast<std::size_t>(k)] += s.sum[k];
    for (int k = 0; k < 6; ++k) outer[static_cast<std::size_t>(k)] += s.outer[static_cast<std::size_t>(k)];
  }
  /// `s` is relative to a centre `d` along `axis` from this voxel's (d = +-voxel size):
  /// q' = q + d e_axis, so sum' = sum + n d e_axis and outer' gains d (sum e^T + e sum^T) + n d^2 e e^T.
  void addShifted(const PointStats& s, int axis, double d) {
    static constexpr int kIndex[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};
    add(s);
    const auto a = static_cast<std::size_t>(axis);
    for (int j = 0; j < 3; ++j) outer[static_cast<std::size_t>(kIndex[axis][j])] += d * s.sum[j];
    outer[static_cast<std::size_t>(kIndex[axis][axis])] += d * s.sum[axis] + s.n * d * d;  // the diagonal gets 2 d sum_a
    sum[a] += s.n * d;
  }
  Eigen::Vector3d sumVector() const { return {sum[0], sum[1], sum[2]}; }
  Eigen::Matrix3d outerMatrix() const {
    Eigen::Matrix3d m;
    m << outer[0], outer[1], outer[2], outer[1], outer[3], outer[4], outer[2], outer[4], outer[5];
    return m;
  }
};

/// e_curv = lambda_min(C) / tr(C) of the covariance of n points with these sums (0 for
/// fewer than 3 points or no spread). Its maximum, for isotropic points, is 1/3.
///
/// lambda_min is the smallest root of the characteristic polynomial
/// p(l) = l^3 - tr l^2 + c1 l - c0 (c1: sum of the principal 2x2 minors, c0: det C), found
/// by Newton's method from l = 0. All roots of a covariance are >= 0, and below the
/// smallest p is increasing and concave (p'' = 6 l - 2 tr < 0 there), so every step lands
/// between the last iterate and the root: the iteration rises monotonically to lambda_min
/// without overshooting. A flat patch (lambda_min << the others, the common case) takes
/// two or three steps, cheaper than the trigonometric closed form's acos and cos.
inline double curvatureRatio(double n, const Eigen::Vector3d& sum, const Eigen::Matrix3d& outer) {
  if (n < 3) return 0.0;
  const double inv_n = 1.0 / n;  // one division, not nine
  const Eigen::Vector3d m = sum * inv_n;
  const double a = outer(0, 0) * inv_n - m.x() * m.x(), b = outer(1, 1) * inv_n - m.y() * m.y(), c = outer(2, 2) * inv_n - m.z() * m.z();
  const double d = outer(0, 1) * inv_n - m.x() * m.y(), e = outer(1, 2) * inv_n - m.y() * m.z(), f = outer(0, 2) * inv_n - m.x() * m.z();
  const double tr = a + b + c;
  if (!(tr > 1e-12)) return 0.0;
  const double c1 = a * b + b * c + a * c - d * d - e * e - f * f;
  const double c0 = a * b * c + 2 * d * e * f - a * e * e - b * f * f - c * d * d;
  double l = 0;
  // A triple root (isotropic points) converges only linearly, by 2/3 a step, and is found
  // to ~5e-6 of tr (p is then a difference of cubes near the rounding): below the
  // scores' 1/65535 after e_curv's scale of 3.
  for (int step = 0; step < 60; ++step) {
    const double p = ((l - tr) * l + c1) * l - c0;
    const double slope = (3 * l - 2 * tr) * l + c1;
    if (!(slope > 0)) break;  // at a multiple root: l is lambda_min
    const double dl = p / slope;
    l -= dl;
    if (std::abs(dl) <= 1e-9 * tr) break;
  }
  // lambda_min is at most the mean eigenvalue tr / 3; near a triple root rounding in p
  // (cube-root of the machine epsilon: ~5e-6 of tr) can step past it.
  return std::clamp(l / tr, 0.0, 1.0 / 3.0);
}

/// acos(x) for x in [0, 1] by Abramowitz & Stegun 4.4.46 (within 5e-8 rad; the leading
/// coefficient set to pi/2 so that 0 and 1 are exact): the library acos was a tenth of
/// the scoring time, six calls per voxel.
inline double acosUnit(double x) {
  const double p = -0.0012624911;
  const double poly = M_PI / 2 + x * (-0.2145988016 + x * (0.0889789874 + x * (-0.0501743046 + x * (0.0308918810 + x * (-0.0170881256 + x * (0.0066700901 + x * p))))));
  return std::sqrt(1.0 - x) * poly;
}

/// e_nchg: mean over the neighbours' unit normals of min(1, angle / (pi/2)), the angle
/// between unoriented normals (|dot|). 0 without neighbours.
template <typename It>
double normalChange(const Eigen::Vector3d& n, It begin, It end) {
  double sum = 0;
  int count = 0;
  for (It it = begin; it != end; ++it) {
    const Eigen::Vector3d& u = *it;
    const double c = std::clamp(std::abs(n.dot(u)), 0.0, 1.0);
    sum += std::min(1.0, acosUnit(c) * (2 / M_PI));  // a product: six per voxel, a division cost several times as much
    ++count;
  }
  return count ? sum / count : 0.0;
}
template <typename Range>
double normalChange(const Eigen::Vector3d& n, const Range& neighbours) {
  return normalChange(n, std::begin(neighbours), std::end(neighbours));
}

/// Surface-band gating: soft g(d) = clip(1 - d/b, alpha, 1); hard: 1 within b, else 0.
inline double bandGate(double d, double b, double alpha, bool soft) {
  if (!soft) return d <= b ? 1.0 : 0.0;
  return std::clamp(1.0 - d / b, alpha, 1.0);
}

struct Weights {
  double conc = 1, neigh = 1, grad = 1, curv = 1, nchg = 1;
};

/// e_sem: the weighted mean of e_conc and e_neigh.
inline double semanticEvidence(double conc, double neigh, const Weights& w) { return (w.conc * conc + w.neigh * neigh) / (w.conc + w.neigh); }

/// e_geom: e_grad masked by max(e_curv, e_nchg), then the weighted mean of the three.
inline double geometricEvidence(double grad, double curv, double nchg, const Weights& w) {
  const double masked = grad * std::max(curv, nchg);
  return (w.grad * masked + w.curv * curv + w.nchg * nchg) / (w.grad + w.curv + w.nchg);
}

/// EMA: s <- (1 - beta) s + beta e.
inline double ema(double s, double e, double beta) { return (1 - beta) * s + beta * e; }

/// The four-way category of a voxel's scores (paper's table 2).
enum class Category { Certain = 0, SemanticOnly = 1, GeometricOnly = 2, Both = 3 };
inline Category categoryOf(double s_sem, double s_geom, double tau_sem, double tau_geom) {
  const bool sem = s_sem >= tau_sem, geom = s_geom >= tau_geom;
  return sem ? (geom ? Category::Both : Category::SemanticOnly) : (geom ? Category::GeometricOnly : Category::Certain);
}

}  // namespace semesh::unc
