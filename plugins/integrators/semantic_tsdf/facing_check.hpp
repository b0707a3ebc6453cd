#pragma once
// The one piece of scene knowledge the masks cannot get wrong: the top of a floor is seen
// only from above it, the underside of a ceiling only from below. A point that a mask calls
// "floor" and that lies above the sensor which saw it belongs to a wrong-class segment (the
// model mislabels whole segments), so its label is dropped before it votes; its geometry
// is fused as usual. This needs "up" in the map's frame: lio's world is level (gravity is
// -z), and so are the simulator's and most datasets' ground-truth frames.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "semesh/class_table.hpp"
#include "semesh/point_types.hpp"

namespace semesh::tsdf {

class FacingCheck {
 public:
  FacingCheck() = default;  ///< off: contradicts nothing
  /// `up` need not be unit length; a zero vector leaves the check off.
  FacingCheck(const ClassTable& classes, const Eigen::Vector3d& up) {
    if (up.norm() == 0) return;
    up_ = up.normalized();
    facing_.assign(0x10000, Facing::Any);
    for (const ClassInfo& c : classes.all()) facing_[c.id] = c.facing;
  }

  bool enabled() const { return !facing_.empty(); }

  /// True when a point of class `label` at `p` (map frame) cannot have been seen from
  /// `origin` as that class: an up-facing class above the sensor, a down-facing one below.
  bool contradicts(std::uint16_t label, const Eigen::Vector3d& p, const Eigen::Vector3d& origin) const {
    if (facing_.empty() || label == kNoLabel) return false;
    const Facing f = facing_[label];
    if (f == Facing::Any) return false;
    const double height = up_.dot(p - origin);
    return f == Facing::Up ? height > 0 : height < 0;
  }

 private:
  Eigen::Vector3d up_ = Eigen::Vector3d::UnitZ();
  std::vector<Facing> facing_;  ///< by label id; empty: off
};

}  // namespace semesh::tsdf
