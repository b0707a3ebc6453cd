#pragma once
#include <cstdint>

namespace semesh {

/// Time everywhere in semesh: nanoseconds since the Unix epoch.
using Timestamp = std::int64_t;

constexpr Timestamp kNsPerSecond = 1000000000LL;

inline double toSeconds(Timestamp t) { return static_cast<double>(t) * 1e-9; }
inline Timestamp fromSeconds(double s) {
  return static_cast<Timestamp>(s * 1e9 + (s >= 0 ? 0.5 : -0.5));
}

}  // namespace semesh
