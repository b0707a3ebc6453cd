#pragma once
// The per-voxel rules of the label-aware TSDF (paper eqs. 2-4), as pure functions so that
// each can be checked against hand-computed values.
#include <algorithm>
#include <cmath>
#include <vector>

namespace semesh::tsdf {

/// eq. 2: confidence increment of a label observed at range r, a log-normal density in
/// ln(max(0, r - r0)); 0 at or below r0.
inline double lognormalIncrement(double r, double r0, double mu, double sigma) {
  const double x = r - r0;
  if (!(x > 0)) return 0.0;
  const double z = (std::log(x) - mu) / sigma;
  return std::exp(-0.5 * z * z) / (x * sigma * std::sqrt(2.0 * M_PI));
}

/// eq. 2's increment, tabulated: there is one label vote per hit voxel and scan, and a log
/// and an exp for each would dominate the label fusion. Linear interpolation at
/// 4 mm over the first 64 m (64 KiB; error below a tenth of the histogram's fixed-point
/// unit, tested); ranges beyond the table are computed exactly.
class ConfidenceTable {
 public:
  ConfidenceTable() = default;
  ConfidenceTable(double r0, double mu, double sigma, double step = 0.004, double span = 64.0)
      : r0_(r0), mu_(mu), sigma_(sigma), inv_step_(1.0 / step) {
    const auto n = static_cast<std::size_t>(std::ceil(span / step)) + 1;
    table_.resize(n);
    for (std::size_t i = 0; i < n; ++i) table_[i] = static_cast<float>(lognormalIncrement(r0 + static_cast<double>(i) * step, r0, mu, sigma));
    last_ = static_cast<double>(n - 1);
  }
  double operator()(double r) const {
    const double x = (r - r0_) * inv_step_;
    if (!(x > 0)) return 0.0;
    if (!(x < last_)) return lognormalIncrement(r, r0_, mu_, sigma_);
    const auto i = static_cast<std::size_t>(x);
    const double f = x - static_cast<double>(i);
    return table_[i] + f * (static_cast<double>(table_[i + 1]) - table_[i]);
  }

 private:
  double r0_ = 0, mu_ = 0, sigma_ = 1, inv_step_ = 1, last_ = 0;
  std::vector<float> table_;
};

/// f_range: the multiplier of the first bucket whose upper edge exceeds r (edges sorted,
/// multipliers one longer than edges: the last applies beyond the last edge).
inline double rangeMultiplier(double r, const std::vector<double>& edges, const std::vector<double>& multipliers) {
  for (std::size_t i = 0; i < edges.size(); ++i)
    if (r < edges[i]) return multipliers[i];
  return multipliers.back();
}

/// eq. 3: mu(l, r) = clip(mu0 * f_label(l) * f_range(r), mu_min, mu_max).
inline double dynamicTruncation(double mu0, double f_label, double f_range, double mu_min, double mu_max) {
  return std::clamp(mu0 * f_label * f_range, mu_min, mu_max);
}

/// An observation's base weight: `weighting` 0 constant, 1 1 / z^2 (z the sensor-frame
/// depth), 2 1 / r^2 (r its range), the square floored at 1e-2 m^2.
inline double observationWeight(int weighting, double z, double r) {
  return weighting == 1 ? 1.0 / std::max(z * z, 1e-2) : (weighting == 2 ? 1.0 / std::max(r * r, 1e-2) : 1.0);
}

/// A mask score read as a probability: inside [0, 1] as it is, above it 1, below it or NaN 0.
inline float clampedScore(float c) { return c >= 0.0f && c <= 1.0f ? c : (c > 1.0f ? 1.0f : 0.0f); }

enum class Normalization { Paper, Standard };

struct FusionParams {
  double epsilon = 0.1;     ///< behind-surface drop-off starts at -epsilon (= voxel size)
  double gamma = 1.5;       ///< sparsity compensation inside the band
  double w_max = 255.0;
  bool drop_off = true;
  bool sparsity = true;
  Normalization normalization = Normalization::Standard;
};

/// eqs. 4a-4e: fuses one observation (signed distance phi, base weight w, truncation mu)
/// into a voxel's (phi_v, w_v). phi must lie in [-mu, mu] for the caller to ask.
inline void fuse(float& phi_v, float& w_v, double phi, double w, double mu, const FusionParams& p) {
  double wt = w;
  if (p.drop_off && phi < -p.epsilon) wt = w * (mu + phi) / (mu - p.epsilon);  // 4a: fades to 0 at -mu
  if (p.sparsity && std::abs(phi) < mu) wt *= p.gamma;                           // 4b
  if (!(wt > 0)) return;
  const double w_sum = static_cast<double>(w_v) + wt;
  const double w_new = std::min(p.w_max, w_sum);                                  // 4c
  // 4d: the paper divides by the clamped weight; the standard running mean by w_v + wt.
  const double denom = p.normalization == Normalization::Paper ? w_new : w_sum;
  const double phi_new = (wt * phi + static_cast<double>(w_v) * phi_v) / denom;
  phi_v = static_cast<float>(std::clamp(phi_new, -mu, mu));                       // 4e
  w_v = static_cast<float>(w_new);
}

}  // namespace semesh::tsdf
