#pragma once
// Colours shared by the exporters and the viewers, so that a PLY written with
// `colour: s_geom` and the viewer's s_geom mode show the same thing.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace semesh {

using Rgb = std::array<std::uint8_t, 3>;

/// For vertices without a value (no instance, no scalar).
constexpr Rgb kNoValueGrey{{180, 180, 180}};
/// Surface without a class: a dark slate, unlike any class colour (the wall is a mid grey), so
/// that what the labels did not reach reads as a gap, not as a class.
constexpr Rgb kUnlabelledColour{{80, 80, 95}};

/// Blue (0) -> green (0.5) -> red (1); t is clamped to [0, 1].
inline Rgb scalarRamp(double t) {
  t = std::isfinite(t) ? std::clamp(t, 0.0, 1.0) : 0.0;
  return {{static_cast<std::uint8_t>(std::lround(255 * t)), static_cast<std::uint8_t>(std::lround(255 * (1 - std::abs(2 * t - 1)))),
           static_cast<std::uint8_t>(std::lround(255 * (1 - t)))}};
}

/// The paper's four-way breakdown of a surface voxel by its two flags.
enum class UncertaintyCategory { Certain = 0, SemanticOnly = 1, GeometricOnly = 2, Both = 3 };

inline UncertaintyCategory categoryOf(double s_sem, double s_geom, double tau_sem, double tau_geom) {
  const bool sem = s_sem >= tau_sem, geom = s_geom >= tau_geom;
  if (sem && geom) return UncertaintyCategory::Both;
  if (sem) return UncertaintyCategory::SemanticOnly;
  if (geom) return UncertaintyCategory::GeometricOnly;
  return UncertaintyCategory::Certain;
}

/// Certain grey, semantic only blue, geometric only orange, both red.
inline Rgb categoryColour(UncertaintyCategory c) {
  switch (c) {
    case UncertaintyCategory::Both: return {{220, 30, 30}};
    case UncertaintyCategory::SemanticOnly: return {{40, 90, 230}};
    case UncertaintyCategory::GeometricOnly: return {{240, 150, 20}};
    case UncertaintyCategory::Certain: break;
  }
  return {{190, 190, 190}};
}

inline const char* categoryName(UncertaintyCategory c) {
  switch (c) {
    case UncertaintyCategory::Both: return "both";
    case UncertaintyCategory::SemanticOnly: return "semantic only";
    case UncertaintyCategory::GeometricOnly: return "geometric only";
    case UncertaintyCategory::Certain: break;
  }
  return "certain";
}

}  // namespace semesh
