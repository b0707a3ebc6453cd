#pragma once
// A labelled LiDAR scan of the wall x = 3 m (y in [-1, 1), z in [-0.5, 0.5], 2.5 cm apart)
// seen from the origin, for the integrator's tests.
#include <cstdint>

#include "semesh/point_types.hpp"

namespace semesh::test {

/// Class `label`; mask segment `left` for y < 0 and `right` for y >= 0 (0: that half is not
/// in the scan; equal ids: one segment). Segment ids carry the camera frame in bits 16-31,
/// as the label transfer writes them.
inline LabelledCloud wallScan(std::uint16_t label, std::uint32_t left, std::uint32_t right) {
  LabelledCloud pts;
  for (int i = -40; i < 40; ++i)
    for (int j = -20; j <= 20; ++j) {
      LabelledPoint p;
      p.x = 3.0f;
      p.y = 0.025f * i + 0.0013f;
      p.z = 0.025f * j + 0.0011f;
      p.label = label;
      p.instance = p.y < 0 ? left : right;
      p.confidence = 1.0f;
      if (p.instance != 0) pts.push_back(p);
    }
  return pts;
}

}  // namespace semesh::test
