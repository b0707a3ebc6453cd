#pragma once
// Conversions of values read from files: a plain cast of a double outside the target's
// range (a colour of 292, a label of -1, NaN) is undefined behaviour (found by fuzzing).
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

}  // namespace semesh
