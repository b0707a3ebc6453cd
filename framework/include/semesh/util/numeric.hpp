#pragma once
// Conversions of values read from files: a plain cast of a double outside the target's
// range (a colour of 292, a label of -1, NaN) is undefined behaviour (found by fuzzing).
#include <cmath>
#include <limits>

namespace semesh {

/// `v` clamped into T's range; NaN becomes 0.
template <typename T>
T clampTo(double v) {
  if (!(v == v)) return T(0);
  if (v <= static_cast<double>(std::numeric_limits<T>::lowest())) return std::numeric_limits<T>::lowest();
  if (v >= static_cast<double>(std::numeric_limits<T>::max())) return std::numeric_limits<T>::max();
  return static_cast<T>(v);
}

/// `v` as a float: NaN stays NaN, values beyond float's range become +-infinity (so
/// that finiteness checks still see them).
inline float toFloat(double v) {
  if (!(v == v)) return std::numeric_limits<float>::quiet_NaN();
  if (v > static_cast<double>(std::numeric_limits<float>::max())) return std::numeric_limits<float>::infinity();
  if (v < -static_cast<double>(std::numeric_limits<float>::max())) return -std::numeric_limits<float>::infinity();
  return static_cast<float>(v);
}

/// std::lround(x): the nearest integer, halves away from zero. Inline below 2^23, where
/// the truncation and the rest are exact; the library's call beyond (and for NaN).
/// Pixel coordinates are rounded tens of millions of times a run: the call was the cost.
inline long roundHalfAway(float x) {
  if (!(std::fabs(x) < 8388608.0f)) return std::lround(x);
  const long whole = static_cast<long>(x);          // towards zero
  const float rest = x - static_cast<float>(whole);  // exact, in (-1, 1)
  return rest >= 0.5f ? whole + 1 : (rest <= -0.5f ? whole - 1 : whole);
}

/// std::llround(x), inline below 2^52 as roundHalfAway(float) is below 2^23.
inline long long roundHalfAway(double x) {
  if (!(std::fabs(x) < 4503599627370496.0)) return std::llround(x);
  const long long whole = static_cast<long long>(x);
  const double rest = x - static_cast<double>(whole);
  return rest >= 0.5 ? whole + 1 : (rest <= -0.5 ? whole - 1 : whole);
}

}  // namespace semesh
