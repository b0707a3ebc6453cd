#include <Eigen/Dense>

#include "registration.hpp"
#include "semesh/util/so3.hpp"

namespace semesh::lidar_odometry {
namespace {

class PointToPlane : public ScanRegistration {
 public:
  explicit PointToPlane(const RegistrationSettings& s) : s_(s) {}

  RegistrationResult align(const std::vector<Eigen::Vector3d>& pts, const LocalMap& map, const Eigen::Isometry3d& guess,
                           double threshold, bool again) override {
    RegistrationResult r;
    Eigen::Matrix3d R = guess.linear();
    Eigen::Vector3d t = guess.translation();
    again = again && planes_.size() == pts.size();
    planes_.resize(pts.size());
    // Geman-McClure: w(z) = (k / (k + z^2))^2 with k = scale^2 (w(0) = 1) down-weights
    // residuals beyond the scale smoothly, so that the gate's exact value matters little.
    const double scale = threshold / 3.0, k = scale * scale;
    const double neighbourhood = s_.neighbourhood * s_.neighbourhood;
    bool search = !again;
    for (int it = 0; it < s_.max_iterations; ++it) {
      Eigen::Matrix<double, 6, 6> HtH = Eigen::Matrix<double, 6, 6>::Zero();
      Eigen::Matrix<double, 6, 1> Htz = Eigen::Matrix<double, 6, 1>::Zero();
      int count = 0;
      for (std::size_t i = 0; i < pts.size(); ++i) {
        const Eigen::Vector3d pw = R * pts[i] + t;
        LocalPlane& pl = planes_[i];
        if (search) pl.valid = map.fitPlane(pw, neighbourhood, s_.flatness, pl);
        if (!pl.valid) continue;
        const double z = pl.n.dot(pw) + pl.d;
        if (std::abs(z) > threshold) continue;
        // Right perturbation R * Exp(dtheta), t + dt (as lio's filter update).
        Eigen::Matrix<double, 1, 6> H;
        H.leftCols<3>() = -pl.n.transpose() * R * skew(pts[i]);
        H.rightCols<3>() = pl.n.transpose();
        const double denom = k + z * z;
        const double w = (k / denom) * (k / denom);
        HtH.noalias() += w * H.transpose() * H;
        Htz.noalias() += w * H.transpose() * z;
        ++count;
      }
      r.correspondences = count;
      r.iterations = it + 1;
      if (count < 6) break;
      if (it == 0) {
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(HtH.bottomRightCorner<3, 3>());
        const auto ev = es.eigenvalues();
        r.translation_conditioning = ev(2) > 0 ? ev(0) / ev(2) : 0;
      }
      const Eigen::Matrix<double, 6, 1> dx = -HtH.ldlt().solve(Htz);
      if (!dx.allFinite()) break;
      R = R * expSO3(dx.head<3>());
      t += dx.tail<3>();
      const double step = dx.norm();
      if (!search && step < s_.convergence) break;
      // Planes follow the pose while it still moves by a good part of a map cell.
      search = step > 0.01;
    }
    Eigen::Quaterniond q(R);
    q.normalize();
    r.T_W_L.linear() = q.toRotationMatrix();
    r.T_W_L.translation() = t;
    return r;
  }

 private:
  RegistrationSettings s_;
  std::vector<LocalPlane> planes_;
};

}  // namespace

std::unique_ptr<ScanRegistration> makePointToPlane(const RegistrationSettings& settings) {
  return std::make_unique<PointToPlane>(settings);
}

}  // namespace semesh::lidar_odometry
