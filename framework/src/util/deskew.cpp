#include "semesh/util/deskew.hpp"

#include <algorithm>
#include <vector>

namespace semesh {

void deskewInPlace(LidarCloud& cloud, Timestamp scan_stamp, const Eigen::Isometry3d& T_W_Lend,
                   const std::function<Eigen::Isometry3d(Timestamp)>& T_W_L_at, std::int32_t bin_ns) {
  if (cloud.empty()) return;
  std::int32_t lo = cloud.points.front().t_ns, hi = lo;
  for (const auto& p : cloud.points) {
    lo = std::min(lo, p.t_ns);
    hi = std::max(hi, p.t_ns);
  }
  const std::size_t bins = static_cast<std::size_t>((static_cast<std::int64_t>(hi) - lo) / bin_ns) + 1;
  std::vector<Eigen::Isometry3f> T(bins);
  std::vector<char> ready(bins, 0);
  const Eigen::Isometry3d T_Lend_W = T_W_Lend.inverse();
  for (auto& p : cloud.points) {
    const std::size_t b = static_cast<std::size_t>((static_cast<std::int64_t>(p.t_ns) - lo) / bin_ns);
    if (!ready[b]) {
      const Timestamp t = scan_stamp + lo + static_cast<Timestamp>(b) * bin_ns + bin_ns / 2;
      T[b] = (T_Lend_W * T_W_L_at(std::min<Timestamp>(t, scan_stamp + hi))).cast<float>();
      ready[b] = 1;
    }
    const Eigen::Vector3f q = T[b] * p.getVector3fMap();
    p.x = q.x();
    p.y = q.y();
    p.z = q.z();
  }
}

}  // namespace semesh
