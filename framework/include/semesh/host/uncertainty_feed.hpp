#pragma once
// How the host hands an uncertainty stage the scan the integrator just fused.
#include <Eigen/Geometry>

#include "semesh/export.hpp"
#include "semesh/stages.hpp"
#include "semesh/util/grouped_points.hpp"

namespace semesh {

/// As the integrator's grouped points when both plugins opt in (semesh/util/grouped_points.hpp),
/// else as the points (Uncertainty::observe).
class SEMESH_API UncertaintyFeed {
 public:
  /// Connects the two when the uncertainty stage takes grouped points and the integrator
  /// keeps them; call before the first scan. Either may be null (nothing to feed).
  UncertaintyFeed(Integrator* integrator, Uncertainty* uncertainty);
  void operator()(const LabelledCloud& points_L, const Eigen::Isometry3d& T_W_L) const;
  bool grouped() const { return source_ != nullptr; }

 private:
  Uncertainty* uncertainty_;
  GroupedPointsSource* source_ = nullptr;  ///< both connected, or null
  GroupedPointsSink* sink_ = nullptr;
};

}  // namespace semesh
