#pragma once
// Motion correction of a sweep: every point moved from the sensor pose at its own time to
// the pose at the reference (scan-end) time.
#include <functional>

#include "semesh/export.hpp"
#include "semesh/messages.hpp"

namespace semesh {

/// p_Lend = T_W_Lend^-1 * T_W_L(t_i) * p_i for every point, in place. Poses are asked for
/// once per `bin_ns` of point time (points of a spinning LiDAR come in thousands of
/// distinct times; 20 us bins move a point at 10 m by under 1 mm at 5 rad/s).
SEMESH_API void deskewInPlace(LidarCloud& cloud, Timestamp scan_stamp, const Eigen::Isometry3d& T_W_Lend,
                              const std::function<Eigen::Isometry3d(Timestamp)>& T_W_L_at, std::int32_t bin_ns = 20000);

}  // namespace semesh
