#include "semesh/camera_model.hpp"

#include <algorithm>
#include <cmath>

namespace semesh {

CameraModel::CameraModel(const CameraIntrinsics& in) : in_(in) {
  for (std::size_t i = 0; i < in.coeffs.size() && i < 5; ++i) k_[i] = in.coeffs[i];
  // The valid field of view: march outwards along each image diagonal in normalised
  // coordinates until the model's pixel leaves the image or stops moving outwards.
  const double corners[4][2] = {{-in.cx / in.fx, -in.cy / in.fy}, {(in.width - in.cx) / in.fx, -in.cy / in.fy},
                                {-in.cx / in.fx, (in.height - in.cy) / in.fy}, {(in.width - in.cx) / in.fx, (in.height - in.cy) / in.fy}};
  if (in.model == DistortionModel::RadTan) {
    double limit = 0;
    for (const auto& c : corners) {
      const double len = std::hypot(c[0], c[1]);
      const double dx = c[0] / len, dy = c[1] / len;
      double prev = -1, r = 0;
      for (; r < 5.0; r += 0.005) {
        const Eigen::Vector2d uv = distort(Eigen::Vector3d(dx * r, dy * r, 1.0));
        const double dist = std::hypot(uv.x() - in.cx, uv.y() - in.cy);
        if (dist <= prev) break;  // folding back
        prev = dist;
        if (uv.x() < -1 || uv.y() < -1 || uv.x() > in.width || uv.y() > in.height) break;
      }
      limit = std::max(limit, r);
    }
    max_r2_ = limit * limit;
  } else if (in.model == DistortionModel::Equidistant) {
    double limit = 0;
    for (const auto& c : corners) {
      const double len = std::hypot(c[0], c[1]);
      double prev = -1, th = 0;
      for (; th < M_PI * 0.999; th += 0.002) {
        const double t2 = th * th;
        const double thd = th * (1 + k_[0] * t2 + k_[1] * t2 * t2 + k_[2] * t2 * t2 * t2 + k_[3] * t2 * t2 * t2 * t2);
        if (thd <= prev) break;
        prev = thd;
        if (thd > len * 1.02) break;
      }
      limit = std::max(limit, th);
    }
    max_theta_ = std::min(limit, M_PI / 2 * 0.999);
  } else {
    max_r2_ = 1e12;
  }
}

Eigen::Vector2d CameraModel::distort(const Eigen::Vector3d& p) const {
  const double x = p.x() / p.z(), y = p.y() / p.z();
  double xd = x, yd = y;
  if (in_.model == DistortionModel::RadTan) {
    const double r2 = x * x + y * y;
    const double radial = 1 + k_[0] * r2 + k_[1] * r2 * r2 + k_[4] * r2 * r2 * r2;
    xd = x * radial + 2 * k_[2] * x * y + k_[3] * (r2 + 2 * x * x);
    yd = y * radial + k_[2] * (r2 + 2 * y * y) + 2 * k_[3] * x * y;
  } else if (in_.model == DistortionModel::Equidistant) {
    const double r = std::sqrt(x * x + y * y);
    if (r > 1e-12) {
      const double th = std::atan(r), t2 = th * th;
      const double thd = th * (1 + k_[0] * t2 + k_[1] * t2 * t2 + k_[2] * t2 * t2 * t2 + k_[3] * t2 * t2 * t2 * t2);
      xd = x * thd / r;
      yd = y * thd / r;
    }
  }
  return Eigen::Vector2d(in_.fx * xd + in_.cx, in_.fy * yd + in_.cy);
}

bool CameraModel::project(const Eigen::Vector3d& p, Eigen::Vector2d& uv, double min_depth) const {
  if (!(p.z() > min_depth)) return false;
  const double x = p.x() / p.z(), y = p.y() / p.z();
  if (in_.model == DistortionModel::Equidistant) {
    if (std::atan(std::sqrt(x * x + y * y)) > max_theta_) return false;
  } else if (x * x + y * y > max_r2_) {
    return false;
  }
  uv = distort(p);
  return uv.x() >= -0.5 && uv.y() >= -0.5 && uv.x() < in_.width - 0.5 && uv.y() < in_.height - 0.5;
}

}  // namespace semesh
